// The JavaScript lab's answers, for tests/test_web.py to compare with Python's: reads a JSON
// request on stdin, prints one JSON object on stdout.
//
// Request: {bodies: {NAME: {check: bool, walk: steps, start: state}}, schedules: [NAME...],
//           solve: [{rew, gamma}], qlearning: [{seed, steps, eta, epsilon, gamma, reward}],
//           name: [[policy, start]...]}
// Answer:  {bodies: {NAME: {check: [rows], walk: {...}, seconds}}, schedules: {NAME: [...]},
//           solve: [policy...], qlearning: [{policy, name, story}], name: [...],
//           classify: moves, trans: table, seconds}

import { checkEpsilon, classify, gaitCycle, gaitName, LabInputError, policyIteration,
  qLearning, story, TableEnv, transitionTable } from '../src/lab.js';
import { check, easeSchedule, legShape, loadLab, loadMujoco, walk, WalkerSim } from '../src/sim.js';

const started = performance.now();
const chunks = [];
for await (const chunk of process.stdin) chunks.push(chunk);
const request = JSON.parse(Buffer.concat(chunks).toString('utf8') || '{}');

const { lab, read } = await loadLab();
const mujoco = await loadMujoco();
const answer = { bodies: {}, schedules: {} };

const CHECK_FIELDS = ['state', 'action', 'next_state', 'expected', 'dx', 'fell', 'reward',
  'energy', 'flight', 'peak_accel', 'slip', 'y_position', 'roll', 'pitch', 'yaw', 'tilt', 'split'];

for (const [body, asked] of Object.entries(request.bodies ?? {})) {
  const t = performance.now();
  const sim = await WalkerSim.create({ mujoco, lab, read, body });
  const out = {};
  if (asked.check) {
    out.check = check(sim).map((row) => Object.fromEntries(CHECK_FIELDS.map((k) => [k, row[k]])));
  }
  if (asked.walk) {
    const report = walk(sim, lab.table_walk_policy, asked.walk, asked.start ?? lab.walk_start);
    out.walk = { distance: report.distance, states: report.states, dx: report.dx,
      falls: report.falls, agree: report.agree, sim_time: report.sim_time };
  }
  sim.delete();
  out.seconds = (performance.now() - t) / 1000;
  answer.bodies[body] = out;
}

// The control schedule of every move of each body's first table leg, plain and each slide design
for (const body of request.schedules ?? []) {
  const entry = lab.bodies[body];
  const leg = legShape(lab, entry.legs[entry.groups[0][0]].shape);
  const chunks = request.chunks;
  const moves = [[0, 1], [1, 0], [2, 3], [3, 2], [0, 3], [3, 0], [1, 2], [2, 1]];
  answer.schedules[body] = moves.map(([start, end]) => ({
    start, end,
    plain: easeSchedule(lab, start, end, chunks, null, leg),
    slides: Object.fromEntries(Object.entries(lab.slides).map(([name, design]) =>
      [name, easeSchedule(lab, start, end, chunks, design, leg)])),
  }));
}

answer.solve = (request.solve ?? []).map(({ rew, gamma }) =>
  policyIteration(lab.table.trans, rew, gamma).policy);

answer.qlearning = (request.qlearning ?? []).map(({ seed, steps, eta, epsilon, gamma, reward }) => {
  const env = new TableEnv(lab.table.trans, lab.rewards[reward], 0);
  const { policy } = qLearning(env, steps, { seed, eta, epsilon, gamma });
  const gait = gaitCycle(policy, lab.table.trans, lab.walk_start);
  return { policy, name: gaitName(lab, gait), story: story(lab, gait) };
});

answer.name = (request.name ?? []).map(([policy, start]) => {
  const gait = gaitCycle(policy, lab.table.trans, start);
  return { name: gaitName(lab, gait), story: story(lab, gait), cycle: gait.cycle };
});

answer.classify = Array.from({ length: 16 }, (_, s) => [0, 1, 2, 3].map((a) => classify(s, a)));
answer.trans = transitionTable(2);

// Bad input is refused with a message
answer.refused = [];
for (const attempt of [
  () => policyIteration(lab.table.trans, lab.table.trans.map((row) => row.map(() => NaN)), 0.9),
  () => checkEpsilon(1.5),
]) {
  try {
    attempt();
    answer.refused.push(null);
  } catch (error) {
    answer.refused.push(error instanceof LabInputError ? error.message : `not refused: ${error}`);
  }
}

answer.seconds = (performance.now() - started) / 1000;
process.stdout.write(`${JSON.stringify(answer)}\n`);

// The lab's page, in the lab's order: (a) the 16 states and the table, (b) the reward, (c) policy
// iteration, (d) walking its gait in physics, (e) the 64-pair check, (f) Q-learning live in
// physics with the crawler's controls, (g) each action's physics, (h) the learnt gait's name.
//
// The physics is sim.js (MuJoCo's WASM build, pinned to Python by tests/test_web.py), the lab is
// lab.js; this module wires them to the page and to window.mjwalkerLab, the hook
// tests/test_browser.py drives the page's own code through.

import { checkEpsilon, checkEta, checkGamma, checkRewards, checkState, gaitCycle, gaitName,
  LabInputError, policyIteration, QLearner, story, TableEnv } from './lab.js';
import { check, loadLab, loadMujoco, WalkerSim } from './sim.js';
import { Curve } from './curve.js';
import { View } from './view.js';

const $ = (id) => document.getElementById(id);
const SKIP_ACTIONS = 500; // mjwalker.clients.live.SKIP_ACTIONS
const FRAME_RATE = 60; // recorded frames per sim second when an action is animated
const SPEEDS = [0.25, 0.5, 1, 2, 4, 8, 16, Infinity]; // multiples of real time; Infinity: no drawing
const TICK_MS = 30; // physics time per animation frame when running flat out
const ACTION_SYMBOLS = ['R\u2195', 'R\u2194', 'L\u2195', 'L\u2194']; // up/down, back/forward

const page = {
  lab: null, read: null, mujoco: null,
  sims: new Map(), sim: null, body: null,
  view: null, curve: null,
  rew: null, rewName: null,
  plan: null, // {policy, value, gait, gamma}
  learner: null, learnOn: 'physics', qSeed: 0,
  task: null, // the animated run: {kind: 'walk' | 'learn', ...}
  paused: false, speed: 2,
  playback: [], playClock: 0,
  stats: null, steps: 0, stepSeconds: 0,
};

// -- messages: refused input is shown, and nothing changes ----------------------------------------

function say(text, kind = 'info') {
  const box = $('message');
  box.textContent = text;
  box.className = kind;
}

/** Run fn; a LabInputError (bad input) is shown and refused, another error shown as a fault. */
function guarded(fn) {
  try {
    return { ok: true, value: fn() };
  } catch (error) {
    const refused = error instanceof LabInputError;
    say(refused ? `Refused: ${error.message}` : `Error: ${error.message}`, 'error');
    if (!refused) console.error(error);
    return { ok: false, message: error.message, refused };
  }
}

const nextFrame = () => new Promise((resolve) => setTimeout(resolve, 0));

// -- bodies --------------------------------------------------------------------------------------

async function simOf(body) {
  if (!page.sims.has(body)) {
    page.sims.set(body, await WalkerSim.create({ mujoco: page.mujoco, lab: page.lab,
      read: page.read, body, state: page.lab.walk_start }));
  }
  return page.sims.get(body);
}

async function setBody(body) {
  if (!(body in page.lab.bodies)) {
    throw new LabInputError(`unknown body ${body}: use one of ${page.lab.body_names.join(', ')}`);
  }
  if (page.body === body) return page.sim;
  stop();
  page.sim = await simOf(body);
  page.body = body;
  page.sim.reset(page.lab.walk_start);
  $('body').value = body;
  page.view.setBody(page.sim);
  resetStats();
  newLearner();
  showState();
  $('body-info').textContent = `${body}: ${page.sim.body.n_legs} legs in ` +
    `${page.sim.body.groups.length} table legs, ${page.sim.model.nq} qpos, ` +
    `${(page.sim.timestep * 1e3).toFixed(1)} ms physics step, ` +
    `${page.sim.actionTime.toFixed(2)} s an action (${page.sim.steps.total} steps)`;
  return page.sim;
}

// -- (a) the 16 states and the table ---------------------------------------------------------------

function poseLabel(pose) {
  return page.lab.table.poses[pose].label;
}

function statePoses(s) {
  return [s % 4, Math.floor(s / 4)]; // [right, left]
}

function drawTable() {
  const { table } = page.lab;
  const rows = [];
  rows.push('<tr><th>state</th><th>right leg</th><th>left leg</th>' +
    table.action_names.map((name, a) => `<th title="${name}">${a}: ${name}</th>`).join('') +
    '</tr>');
  for (let s = 0; s < table.n_states; s++) {
    const [right, left] = statePoses(s);
    rows.push(`<tr id="state-${s}"><td>${s}</td><td>${poseLabel(right)}</td>` +
      `<td>${poseLabel(left)}</td>` + table.trans[s].map((next, a) =>
      `<td class="move ${table.moves[s][a]}">${next} <small>${table.move_names[table.moves[s][a]]}` +
      '</small></td>').join('') + '</tr>');
  }
  $('table').innerHTML = rows.join('');
}

function showState() {
  document.querySelectorAll('#table tr.now').forEach((row) => row.classList.remove('now'));
  const s = page.sim?.state;
  if (s !== undefined && s !== null) $(`state-${s}`)?.classList.add('now');
  $('state-now').textContent = s === undefined ? '' :
    `state ${s} (right ${poseLabel(statePoses(s)[0])}, left ${poseLabel(statePoses(s)[1])}), ` +
    `torso at x = ${page.sim.xPosition().toFixed(3)} m`;
}

// -- (b) the reward ---------------------------------------------------------------------------------

function rewardText(rew) {
  return rew.map((row) => row.map((v) => String(v)).join(' ')).join('\n');
}

/** The reward matrix of a text: 16 lines of 4 numbers (spaces or commas); '#' starts a comment. */
function parseRewards(text) {
  const rows = text.split('\n').map((line) => line.replace(/#.*/, '').trim()).filter(Boolean)
    .map((line) => line.split(/[\s,;]+/).filter(Boolean));
  return checkRewards(rows, page.lab.table.n_states, page.lab.table.n_actions);
}

function usePreset(name) {
  if (!(name in page.lab.rewards)) {
    throw new LabInputError(`no reward preset ${name}: use one of ` +
      `${Object.keys(page.lab.rewards).join(', ')}`);
  }
  page.rew = checkRewards(page.lab.rewards[name]);
  page.rewName = name;
  $('preset').value = name;
  $('rewards').value = rewardText(page.rew);
  say(`Reward: the preset "${name}".`);
}

/** Take the text area's matrix (or refuse it, keeping the reward as it was). */
function applyRewardText(text = null) {
  if (text !== null) $('rewards').value = text;
  const result = guarded(() => parseRewards($('rewards').value));
  if (result.ok) {
    page.rew = result.value;
    page.rewName = Object.keys(page.lab.rewards).find((name) =>
      page.lab.rewards[name].every((row, s) => row.every((v, a) => v === page.rew[s][a]))) ?? null;
    $('preset').value = page.rewName ?? 'custom';
    say(`Reward: ${page.rewName ? `the preset "${page.rewName}"` : 'your matrix'} (16 x 4).`);
    if (page.learnOn === 'table') newLearner();
  }
  return result;
}

// -- (c) policy iteration ----------------------------------------------------------------------------

function policyGrid(element, policy, gait) {
  const where = new Map((gait?.cycle ?? []).map((s, i) => [s, i + 1]));
  const rows = ['<tr><th>left \\ right</th>' +
    [0, 1, 2, 3].map((p) => `<th>${poseLabel(p)}</th>`).join('') + '</tr>'];
  for (let left = 0; left < 4; left++) {
    const cells = [];
    for (let right = 0; right < 4; right++) {
      const s = right + 4 * left;
      const a = policy[s];
      const step = where.get(s);
      cells.push(`<td class="${step ? 'cycle' : ''}" data-state="${s}" data-action="${a}" ` +
        `title="state ${s}: action ${a} (${page.lab.table.action_names[a]})">` +
        `<small>${s}</small> <b>${ACTION_SYMBOLS[a]}</b> ${a}` +
        `${step ? ` <i>#${step}</i>` : ''}</td>`);
    }
    rows.push(`<tr><th>${poseLabel(left)}</th>${cells.join('')}</tr>`);
  }
  element.innerHTML = rows.join('');
}

function gaitCartoon(gait) {
  return gait.cycle.map((s, i) => {
    const [right, left] = statePoses(s);
    const a = gait.actions[i];
    return `<span class="pose" title="right ${poseLabel(right)}, left ${poseLabel(left)}">` +
      `${s}<small> R ${poseLabel(right)} / L ${poseLabel(left)}</small></span>` +
      `<span class="arrow"> \u2192${ACTION_SYMBOLS[a]} ${page.lab.table.moves[s][a]
        .toLowerCase().replace('_', ' ')} \u2192 </span>`;
  }).join('') + '<span class="pose">(again)</span>';
}

function describeGait(policy, start = page.lab.walk_start, rew = null) {
  const gait = gaitCycle(policy, page.lab.table.trans, start, rew);
  return { gait, name: gaitName(page.lab, gait), story: story(page.lab, gait) };
}

/** Policy iteration on the reward taken (b) at gamma (the box, or given); draws the policy and
 * its gait. */
function solve(gamma = null) {
  if (gamma !== null) $('pi-gamma').value = String(gamma);
  return guarded(() => {
    const g = checkGamma($('pi-gamma').value);
    if (!page.rew) throw new LabInputError('choose a reward first');
    const { policy, value } = policyIteration(page.lab.table.trans, page.rew, g);
    const named = describeGait(policy, page.lab.walk_start, page.rew);
    page.plan = { policy, value, gamma: g, ...named };
    policyGrid($('pi-grid'), policy, named.gait);
    $('pi-gait').innerHTML = `<b>${named.story}</b><br>from state ${page.lab.walk_start}: ` +
      `${named.gait.prefix.length ? `${named.gait.prefix.join(' \u2192 ')} then ` : ''}` +
      `the cycle ${named.gait.cycle.join(' \u2192 ')}, reward per step ` +
      `${named.gait.rewardPerStep.toFixed(4)}<div class="cartoon">${gaitCartoon(named.gait)}</div>`;
    say(`Policy iteration (gamma ${g}): ${named.name}.`);
    return { policy, value, name: named.name, story: named.story, cycle: named.gait.cycle };
  });
}

// -- (g) each action's physics ---------------------------------------------------------------------

function resetStats() {
  page.stats = Array.from({ length: 4 }, () => ({ n: 0, energy: 0, flight: 0, peak: 0, dx: 0 }));
  $('last-action').textContent = '';
  drawStats();
}

function record(last) {
  const row = page.stats[last.action];
  row.n += 1;
  row.energy += last.energy;
  row.flight += last.flight;
  row.peak = Math.max(row.peak, last.peak_accel);
  row.dx += last.dx;
}

function drawStats() {
  const { action_names: names } = page.lab.table;
  $('stats').innerHTML = '<tr><th>action</th><th>taken</th><th>mean energy (J)</th>' +
    '<th>mean flight</th><th>largest peak (m/s\u00b2)</th><th>mean dx (m)</th></tr>' +
    page.stats.map((row, a) => `<tr><td>${a}: ${names[a]}</td><td>${row.n}</td>` +
      (row.n ? `<td>${(row.energy / row.n).toFixed(3)}</td><td>${(row.flight / row.n).toFixed(3)}</td>` +
        `<td>${row.peak.toFixed(2)}</td><td>${(row.dx / row.n).toFixed(4)}</td>`
        : '<td></td><td></td><td></td><td></td>') + '</tr>').join('');
  const last = page.sim?.last;
  if (last) {
    $('last-action').textContent = `last: ${last.state} --${last.action}--> ${last.next_state} ` +
      `(table: ${last.expected}, ${page.lab.table.move_names[last.move]}), ` +
      `dx ${last.dx.toFixed(4)} m, energy ${last.energy.toFixed(3)} J, ` +
      `flight ${last.flight.toFixed(3)}, peak ${last.peak_accel.toFixed(2)} m/s\u00b2, ` +
      `reward ${last.reward.toFixed(4)}${last.fell ? ', FELL' : ''}`;
  }
}

/** One action in physics, recording its figures (and its frames when animated). */
function takeAction(a, frames = null) {
  const sim = page.sim;
  if (frames) {
    const every = Math.max(1, Math.round(1 / FRAME_RATE / sim.timestep));
    const torso = sim.body.index.torso_body;
    sim.observer = (step, data) => {
      if (step % every === 0) frames.push(View.snapshot(data, torso));
    };
  }
  const started = performance.now();
  let outcome;
  try {
    outcome = sim.go(a);
  } finally {
    sim.observer = null;
  }
  page.stepSeconds += (performance.now() - started) / 1000;
  page.steps += sim.steps.total;
  record(sim.last);
  return outcome;
}

// -- (d) walking a gait in physics -------------------------------------------------------------------

function walkPolicy() {
  return page.plan?.policy ?? page.lab.table_walk_policy;
}

/** Walk `policy` for `steps` actions from `start` at once (no animation), as
 * mjwalker.physics.trials.walk does: {distance, states, actions, dx, falls, agree}. */
function walkNow(policy, steps, start) {
  const sim = page.sim;
  checkState(start, sim.nStates);
  stop();
  let state = sim.reset(start);
  const x0 = sim.xPosition();
  const out = { states: [state], actions: [], dx: [], falls: 0, agree: 0, steps };
  for (let k = 0; k < steps; k++) {
    const action = policy[state];
    [state] = takeAction(action);
    out.agree += state === sim.last.expected && !sim.last.split;
    out.falls += sim.last.fell;
    out.states.push(state);
    out.actions.push(action);
    out.dx.push(sim.last.dx);
  }
  out.distance = sim.xPosition() - x0;
  showWalk(out);
  page.view.update(sim.data);
  showState();
  drawStats();
  return out;
}

function showWalk(out) {
  $('walk-out').textContent = `${out.actions.length} actions: ${out.distance.toFixed(4)} m ` +
    `(${(out.distance / Math.max(1, out.actions.length)).toFixed(4)} m an action), ` +
    `${out.falls} falls, ${out.agree}/${out.actions.length} reach the table's next state`;
}

function startWalk() {
  const steps = Math.trunc(Number($('walk-steps').value));
  const start = Number($('walk-start').value);
  return guarded(() => {
    if (!(steps > 0 && steps <= 100000)) {
      throw new LabInputError(`actions must be a whole number in 1..100000, got ${$('walk-steps').value}`);
    }
    checkState(start, page.sim.nStates);
    stop();
    const policy = walkPolicy().slice();
    page.sim.reset(start);
    page.task = { kind: 'walk', policy, left: steps,
      out: { states: [start], actions: [], dx: [], falls: 0, agree: 0, steps },
      x0: page.sim.xPosition() };
    page.paused = false;
    say(`Walking ${page.plan ? 'the policy iteration\'s gait' : 'the table\'s walk policy'} ` +
      `for ${steps} actions.`);
  });
}

function walkAction(task, frames) {
  const sim = page.sim;
  const action = task.policy[sim.state];
  const [state] = takeAction(action, frames);
  const { out } = task;
  out.agree += state === sim.last.expected && !sim.last.split;
  out.falls += sim.last.fell;
  out.states.push(state);
  out.actions.push(action);
  out.dx.push(sim.last.dx);
  out.distance = sim.xPosition() - task.x0;
  task.left -= 1;
  if (task.left <= 0) page.task = null;
}

// -- (e) the 64 pairs from rest -----------------------------------------------------------------------

async function runCheck(body = null) {
  if (body !== null) await setBody(body);
  stop();
  say(`Checking the 64 pairs on the ${page.body}...`);
  await nextFrame();
  const started = performance.now();
  const rows = check(page.sim);
  const seconds = (performance.now() - started) / 1000;
  page.steps += rows.length * page.sim.steps.total;
  page.stepSeconds += seconds;
  const agree = rows.filter((r) => r.next_state === r.expected).length;
  const falls = rows.filter((r) => r.fell).length;
  const cells = [];
  for (let s = 0; s < 16; s++) {
    cells.push(`<tr><td>${s}</td>` + rows.slice(4 * s, 4 * s + 4).map((r) =>
      `<td class="${r.next_state === r.expected ? 'agree' : 'disagree'}${r.fell ? ' fell' : ''}">` +
      `${r.next_state}${r.next_state === r.expected ? '' : ` (table ${r.expected})`} ` +
      `<small>${r.dx.toFixed(3)} m${r.fell ? ', fell' : ''}</small></td>`).join('') + '</tr>');
  }
  $('check-table').innerHTML = '<tr><th>state</th><th>0</th><th>1</th><th>2</th><th>3</th></tr>' +
    cells.join('');
  $('check-out').textContent = `${page.body}: ${agree}/64 pairs reach the table's next state, ` +
    `${falls} fall (${seconds.toFixed(1)} s)`;
  say(`The 64 pairs: ${agree} agree with the table, ${falls} fall.`);
  page.sim.reset(page.lab.walk_start);
  page.view.update(page.sim.data);
  showState();
  return { agree, falls, seconds, rows: rows.map((r) => ({ state: r.state, action: r.action,
    next_state: r.next_state, expected: r.expected, dx: r.dx, fell: r.fell, energy: r.energy,
    flight: r.flight, peak_accel: r.peak_accel })) };
}

// -- (f) Q-learning live in physics, (h) the learnt gait -------------------------------------------

/** The physics as the learner's env: the sim's own state, go and reward. */
function physicsEnv() {
  return {
    get state() { return page.sim.state; },
    nStates: page.sim.nStates,
    nActions: page.sim.nActions,
    go(a) {
      try {
        return takeAction(a, page.frames);
      } catch (error) {
        if (error instanceof LabInputError) throw error;
        // a physics fault (MuJoCo warned, NaN): the body is put back at rest in its state
        say(`The physics failed (${error.message}): the body is put back at rest.`, 'error');
        page.sim.reset(page.sim.state);
        return [page.sim.state, 0];
      }
    },
  };
}

function newLearner(seed = page.qSeed) {
  stopLearning();
  const on = page.learnOn;
  const preset = page.lab.q_settings[on === 'physics' ? 'sim' : 'table'];
  const epsilon = guarded(() => checkEpsilon($('epsilon').value));
  const eta = guarded(() => checkEta($('alpha').value));
  const gamma = guarded(() => checkGamma($('q-gamma').value));
  let env;
  if (on === 'physics') {
    page.sim.reset(page.lab.walk_start);
    env = physicsEnv();
  } else {
    env = new TableEnv(page.lab.table.trans, page.rew, 0);
  }
  page.qSeed = seed;
  page.learner = new QLearner(env, {
    eta: eta.ok ? eta.value : preset.eta,
    gamma: gamma.ok ? gamma.value : page.lab.solvers.gamma,
    epsilon: epsilon.ok ? epsilon.value : preset.epsilon,
    q0: preset.q0,
    seed,
  });
  page.curve.reset();
  page.view.update(page.sim.data);
  showLearnt();
  $('learn-out').textContent = `Q reset: every Q value ${preset.q0}; learning on ` +
    `${on === 'physics' ? `the ${page.body}'s physics` : 'the table'}, seed ${seed}.`;
}

function stopLearning() {
  if (page.task?.kind === 'learn') page.task = null;
  page.playback = [];
}

function learnStep(frames = null) {
  page.frames = frames;
  try {
    const step = page.learner.step();
    page.curve.push(step.reward);
    return step;
  } finally {
    page.frames = null;
  }
}

function showLearnt() {
  const { learner } = page;
  if (!learner) return null;
  const named = describeGait(learner.policy);
  policyGrid($('q-grid'), learner.policy, named.gait);
  $('learnt').innerHTML = `After ${learner.t} actions the greedy policy walks ` +
    `<b>${named.story}</b> (cycle ${named.gait.cycle.join(' \u2192 ')})`;
  page.curve.draw();
  return named;
}

function learnedSummary() {
  const named = showLearnt();
  return { policy: page.learner.policy, Q: page.learner.Q, t: page.learner.t,
    name: named.name, story: named.story, cycle: named.gait.cycle,
    curve: page.curve.means.length };
}

/** Learn n actions as fast as they go, drawing progress between chunks (the crawler's skip). */
async function skip(n = SKIP_ACTIONS) {
  const wasRunning = page.task?.kind === 'learn';
  stopLearning();
  page.skipping = true;
  const started = performance.now();
  let done = 0;
  try {
    while (done < n) {
      const chunkStart = performance.now();
      while (done < n && performance.now() - chunkStart < 100) {
        learnStep();
        done += 1;
      }
      $('learn-out').textContent = `skipping: ${done}/${n} actions`;
      if (done < n) await nextFrame();
    }
  } finally {
    page.skipping = false;
  }
  const seconds = (performance.now() - started) / 1000;
  if (page.learnOn === 'physics') {
    page.view.update(page.sim.data);
    drawStats();
    showState();
  }
  showLearnt();
  $('learn-out').textContent = `skipped ${n} actions in ${seconds.toFixed(1)} s`;
  if (wasRunning) startLearning();
  return seconds;
}

function startLearning() {
  if (page.task?.kind !== 'learn') {
    stop();
    page.task = { kind: 'learn' };
  }
  page.paused = false;
  $('pause').textContent = 'pause';
}

// -- the animation loop -------------------------------------------------------------------------------

function stop() {
  page.task = null;
  page.playback = [];
}

let lastTime = null;
let lastDrawn = 0;
function tick(now) {
  const elapsed = lastTime === null ? 0 : Math.min(0.1, (now - lastTime) / 1000);
  lastTime = now;
  if (!page.paused && !page.skipping) {
    try {
      advance(elapsed);
    } catch (error) {
      page.task = null;
      say(`Error: ${error.message}`, 'error');
      console.error(error);
    }
  }
  page.view.render();
  requestAnimationFrame(tick);
}

function advance(elapsed) {
  const speed = page.speed;
  if (page.playback.length) {
    page.playClock += elapsed * speed * FRAME_RATE;
    const k = Math.min(page.playback.length - 1, Math.floor(page.playClock));
    page.view.update(page.playback[k]);
    if (page.playClock >= page.playback.length - 1) {
      page.playback = [];
      page.view.update(page.sim.data);
    } else {
      return;
    }
  }
  const task = page.task;
  if (!task) return;
  const act = (frames) => {
    if (task.kind === 'walk') walkAction(task, frames);
    else learnStep(frames);
  };
  if (speed === Infinity || (task.kind === 'learn' && page.learnOn === 'table')) {
    const started = performance.now();
    while (page.task === task && performance.now() - started < TICK_MS) act(null);
    page.view.update(page.sim.data);
  } else {
    const frames = [];
    act(frames);
    page.playback = frames;
    page.playClock = 0;
  }
  if (task.kind === 'walk') showWalk(task.out);
  const drawnAgo = performance.now() - lastDrawn;
  if (drawnAgo > 200 || !page.task) {
    lastDrawn = performance.now();
    drawStats();
    showState();
    if (task.kind === 'learn') showLearnt();
  }
}

// -- controls -----------------------------------------------------------------------------------------

/** A slider and its number box, kept together; a value the check refuses is shown and undone. */
function slider(name, checker, apply) {
  const range = $(`${name}-range`);
  const box = $(name);
  let good = box.value;
  const take = (value) => {
    const result = guarded(() => checker(value));
    if (result.ok) {
      good = String(result.value);
      box.value = good;
      range.value = good;
      apply(result.value);
    } else {
      box.value = good;
      range.value = good;
    }
    return result;
  };
  range.addEventListener('input', () => take(range.value));
  box.addEventListener('change', () => take(box.value));
  return take;
}

function setSpeed(index) {
  const i = Math.max(0, Math.min(SPEEDS.length - 1, Math.trunc(Number(index))));
  page.speed = SPEEDS[i];
  $('speed').value = String(i);
  $('speed-out').textContent = page.speed === Infinity ? 'flat out (drawn every frame)'
    : `${page.speed}x real time`;
}

function wire() {
  const { lab } = page;
  $('body').innerHTML = lab.body_names.map((b) => `<option>${b}</option>`).join('');
  $('body').addEventListener('change', async () => {
    const result = await setBody($('body').value).catch((error) => say(error.message, 'error'));
    if (result) say(`Body: ${page.body}.`);
  });
  $('preset').innerHTML = Object.keys(lab.rewards).map((r) => `<option>${r}</option>`).join('') +
    '<option value="custom">your matrix</option>';
  $('preset').addEventListener('change', () => {
    if ($('preset').value !== 'custom') guarded(() => usePreset($('preset').value));
  });
  $('apply-rewards').addEventListener('click', () => applyRewardText());
  $('pi-gamma').value = String(lab.solvers.gamma);
  $('solve').addEventListener('click', () => solve());
  $('walk-start').value = String(lab.walk_start);
  $('walk').addEventListener('click', () => startWalk());
  $('walk-stop').addEventListener('click', () => { stop(); say('Stopped.'); });
  $('check').addEventListener('click', () => runCheck());

  const preset = lab.q_settings.sim;
  $('epsilon').value = $('epsilon-range').value = String(preset.epsilon);
  $('alpha').value = $('alpha-range').value = String(preset.eta);
  $('q-gamma').value = $('q-gamma-range').value = String(lab.solvers.gamma);
  page.setEpsilon = slider('epsilon', checkEpsilon, (v) => page.learner?.set({ epsilon: v }));
  page.setAlpha = slider('alpha', checkEta, (v) => page.learner?.set({ eta: v }));
  page.setGamma = slider('q-gamma', checkGamma, (v) => page.learner?.set({ gamma: v }));
  $('speed').max = String(SPEEDS.length - 1);
  $('speed').addEventListener('input', () => setSpeed($('speed').value));
  setSpeed(SPEEDS.indexOf(2));
  $('learn').addEventListener('click', () => { startLearning(); say('Q-learning...'); });
  $('pause').addEventListener('click', () => {
    page.paused = !page.paused;
    $('pause').textContent = page.paused ? 'go on' : 'pause';
  });
  $('skip').addEventListener('click', () => skip(SKIP_ACTIONS));
  $('reset-q').addEventListener('click', () => newLearner());
  $('learn-on').addEventListener('change', () => {
    page.learnOn = $('learn-on').value;
    newLearner();
  });
  $('follow').addEventListener('change', () => { page.view.follow = $('follow').checked; });
  window.addEventListener('resize', () => page.view.resize());
}

// -- the test hook: the page's own functions, for tests/test_browser.py ----------------------------

function pixels() {
  page.view.render(true);
  const gl = page.view.renderer.getContext();
  const { drawingBufferWidth: w, drawingBufferHeight: h } = gl;
  const buffer = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, buffer);
  let robot = 0;
  let distinct = new Set();
  for (let i = 0; i < buffer.length; i += 4) {
    const [r, g, b] = [buffer[i], buffer[i + 1], buffer[i + 2]];
    // the legs' reds and blues (rgba 0.85 0.3 0.25 and 0.25 0.45 0.85, shaded)
    if ((r > 90 && r > 1.6 * g && r > 1.6 * b) || (b > 90 && b > 1.5 * r && b > 1.2 * g &&
        !(Math.abs(r - 159) < 12 && Math.abs(g - 191) < 12 && Math.abs(b - 217) < 12))) robot++;
    if (i % 40 === 0) distinct.add((r >> 4) * 256 + (g >> 4) * 16 + (b >> 4));
  }
  return { width: w, height: h, robot, colours: distinct.size };
}

function hook() {
  return {
    ready: Promise.resolve(true),
    bodies: () => page.lab.body_names,
    body: () => page.body,
    setBody: async (body) => { await setBody(body); return page.body; },
    message: () => $('message').textContent,
    state: () => page.sim.state,
    check: (body = null) => runCheck(body),
    walk: async (policy = null, steps = 160, start = page.lab.walk_start) =>
      walkNow(policy ?? page.lab.table_walk_policy, steps, start),
    usePreset: async (name) => guarded(() => usePreset(name)),
    setRewardText: async (text) => applyRewardText(text),
    setRewards: async (rew) => applyRewardText(rewardText(rew)),
    rewards: () => page.rew,
    policyIteration: async (rew = null, gamma = null) => {
      if (rew !== null) {
        const taken = applyRewardText(rewardText(rew));
        if (!taken.ok) return taken;
      }
      const result = solve(gamma);
      return result.ok ? { ok: true, ...result.value } : result;
    },
    setEpsilon: async (x) => page.setEpsilon(x),
    epsilon: () => page.learner.epsilon,
    learn: async (seed = 0, steps = 1000, on = 'table') => {
      page.learnOn = on;
      $('learn-on').value = on;
      if (on === 'table') {
        const preset = page.lab.q_settings.table;
        page.setEpsilon(preset.epsilon);
        page.setAlpha(preset.eta);
      }
      page.setGamma(page.lab.solvers.gamma);
      newLearner(seed);
      await skip(steps);
      return learnedSummary();
    },
    skip: async (n = SKIP_ACTIONS) => skip(n),
    learnt: async () => learnedSummary(),
    learnerSteps: () => page.learner.t,
    paused: () => page.paused,
    startLearning: async () => startLearning(),
    stop: async () => stop(),
    setSpeed: async (i) => setSpeed(i),
    render: async () => { page.view.render(true); return page.view.frames; },
    pixels: async () => pixels(),
    // The WASM heap: every typed-array view of MuJoCo's data is one of its memory
    heapBytes: () => page.sim.data.qpos.buffer.byteLength,
    stepRate: () => ({ steps: page.steps, seconds: page.stepSeconds,
      stepsPerSecond: page.steps / page.stepSeconds,
      realTime: (page.steps * page.sim.timestep) / page.stepSeconds }),
    /** n actions of the table's walk policy in physics, timed: {seconds, simSeconds, steps}. */
    timeActions: async (n = 100, restartEvery = 200) => {
      stop();
      const sim = page.sim;
      const policy = page.lab.table_walk_policy;
      sim.reset(page.lab.walk_start);
      const started = performance.now();
      for (let k = 0; k < n; k++) {
        if (k && k % restartEvery === 0) sim.reset(sim.state);
        takeAction(policy[sim.state]);
      }
      const seconds = (performance.now() - started) / 1000;
      page.view.update(sim.data);
      return { seconds, steps: n * sim.steps.total, simSeconds: n * sim.actionTime };
    },
  };
}

// -- start ---------------------------------------------------------------------------------------------

async function main() {
  say('Loading MuJoCo (WebAssembly) and the lab...');
  const [{ lab, read }, mujoco] = await Promise.all([loadLab(), loadMujoco()]);
  Object.assign(page, { lab, read, mujoco });
  page.view = new View($('view'));
  page.curve = new Curve($('curve'));
  drawTable();
  wire();
  usePreset(lab.default_reward);
  await setBody(lab.body_names[0]);
  solve();
  requestAnimationFrame(tick);
  say(`Ready: MuJoCo ${lab.mujoco} in WebAssembly, the ${page.body}.`);
  return true;
}

const ready = main();
window.mjwalkerLab = { ...hook(), ready };
ready.catch((error) => {
  say(`The page failed to load: ${error.message}`, 'error');
  console.error(error);
});

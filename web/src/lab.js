// The lab without physics: the table's rules, policy iteration (the lab's eq. 4, with Python's tie
// rule), Q-learning (eq. 6, epsilon-greedy, seeded), gait cycles and gait names.
//
// Everything the lab defines comes from lab.json (mjwalker web --export), which Python writes from
// its own definitions; this module implements what Python computes (mjwalker.lab.table's rules,
// mjwalker.lab.planning, mjwalker.lab.qlearning, mjwalker.lab.cycles, mjwalker.lab.gaits), pinned
// against it by tests/test_web.py. Browser and Node alike: no imports.

export const N_POSES = 4;

/** A refused input: the page shows its message and changes nothing. */
export class LabInputError extends Error {
  constructor(message) {
    super(message);
    this.name = 'LabInputError';
  }
}

// -- the table's rules (mjwalker.lab.table) -----------------------------------------------------

export function nStates(nLegs = 2) {
  return N_POSES ** nLegs;
}

/** The state of leg poses, first leg least significant: right + 4 * left. */
export function encode(poses) {
  return poses.reduce((state, pose, leg) => state + pose * N_POSES ** leg, 0);
}

/** The leg poses of a state: [right, left] for the biped. */
export function decode(state, nLegs = 2) {
  checkState(state, nStates(nLegs));
  return Array.from({ length: nLegs }, (_, leg) => Math.floor(state / N_POSES ** leg) % N_POSES);
}

const isUp = (pose) => pose === 1 || pose === 2;
const isForward = (pose) => pose === 2 || pose === 3;

/** What an action does: [leg, startPose, endPose]. Action 2*leg toggles up/down, 2*leg+1
 * back/forward. */
export function legMove(state, action, nLegs = 2) {
  checkAction(action, 2 * nLegs);
  const leg = Math.floor(action / 2);
  const start = decode(state, nLegs)[leg];
  return [leg, start, action % 2 ? 3 - start : start ^ 1];
}

export function nextState(state, action, nLegs = 2) {
  const [leg, , end] = legMove(state, action, nLegs);
  const poses = decode(state, nLegs);
  poses[leg] = end;
  return encode(poses);
}

export function transitionTable(nLegs = 2) {
  return Array.from({ length: nStates(nLegs) }, (_, s) =>
    Array.from({ length: 2 * nLegs }, (_, a) => nextState(s, a, nLegs)));
}

/** The move an action makes (a name of table.Move: FORWARD_PUSH, BACKWARD_PUSH, FALL, SLIDE,
 * LIFT, LOWER, SWING). */
export function classify(state, action, nLegs = 2) {
  const [leg, pose] = legMove(state, action, nLegs);
  const poses = decode(state, nLegs);
  const othersDown = poses.filter((other, i) => i !== leg && !isUp(other)).length;
  if (action % 2 === 0) {
    if (isUp(pose)) return 'LOWER';
    return othersDown ? 'LIFT' : 'FALL';
  }
  if (isUp(pose)) return 'SWING';
  if (othersDown) return 'SLIDE';
  return isForward(pose) ? 'FORWARD_PUSH' : 'BACKWARD_PUSH';
}

export function moveTable(nLegs = 2) {
  return Array.from({ length: nStates(nLegs) }, (_, s) =>
    Array.from({ length: 2 * nLegs }, (_, a) => classify(s, a, nLegs)));
}

/** The abstract table as an environment: go(a) -> [nextState, reward]. */
export class TableEnv {
  constructor(trans, rew, state = 0) {
    this.trans = trans;
    this.rew = checkRewards(rew, trans.length, trans[0].length);
    this.nStates = trans.length;
    this.nActions = trans[0].length;
    this.state = checkState(state, this.nStates);
  }

  go(a) {
    checkAction(a, this.nActions);
    const r = this.rew[this.state][a];
    this.state = this.trans[this.state][a];
    return [this.state, r];
  }
}

// -- checks: bad input is refused with a message -------------------------------------------------

export function checkState(state, n = 16) {
  if (!Number.isInteger(state) || state < 0 || state >= n) {
    throw new LabInputError(`state ${state}: states are integers in 0..${n - 1}`);
  }
  return state;
}

export function checkAction(action, n = 4) {
  if (!Number.isInteger(action) || action < 0 || action >= n) {
    throw new LabInputError(`action ${action}: actions are integers in 0..${n - 1}`);
  }
  return action;
}

/** A real number in [low, high] (open ends as asked), or a LabInputError naming it. */
export function checkReal(value, name, low, high, { lowOpen = false, highOpen = false } = {}) {
  const v = typeof value === 'string' && value.trim() !== '' ? Number(value) : value;
  const ok = typeof v === 'number' && Number.isFinite(v) &&
    (lowOpen ? v > low : v >= low) && (highOpen ? v < high : v <= high);
  if (!ok) {
    const range = `${lowOpen ? '(' : '['}${low}, ${high}${highOpen ? ')' : ']'}`;
    throw new LabInputError(`${name} must be a number in ${range}, got ${value}`);
  }
  return v;
}

export const checkEpsilon = (v) => checkReal(v, 'epsilon', 0, 1);
export const checkEta = (v) => checkReal(v, 'alpha (eta)', 0, 1, { lowOpen: true });
export const checkGamma = (v) => checkReal(v, 'gamma', 0, 1, { lowOpen: true, highOpen: true });

/** A reward matrix of nStates rows of nActions finite numbers, as plain arrays. */
export function checkRewards(rew, n = 16, m = 4) {
  if (!Array.isArray(rew) && !ArrayBuffer.isView(rew)) {
    throw new LabInputError(`the reward matrix must be ${n} rows of ${m} numbers`);
  }
  if (rew.length !== n) {
    throw new LabInputError(`the reward matrix has ${rew.length} rows: it needs ${n} of ${m}`);
  }
  return Array.from(rew, (row, s) => {
    if (!row || row.length !== m) {
      throw new LabInputError(`reward row ${s} must hold ${m} numbers`);
    }
    return Array.from(row, (r, a) => {
      const v = typeof r === 'string' && r.trim() !== '' ? Number(r) : r;
      if (typeof v !== 'number' || !Number.isFinite(v)) {
        throw new LabInputError(`reward[${s}][${a}] is ${r}: rewards must be finite numbers`);
      }
      return v;
    });
  });
}

// -- policy iteration (mjwalker.lab.planning) ----------------------------------------------------

export const TIE_TOLERANCE = 1e-9;
const EPS = 2 ** -52;
const MAX_VALUE_SCALE = 1e306;

/** The best action of each row of q, ties (within tolerance) going to the lowest. */
export function greedy(q, tolerance = TIE_TOLERANCE) {
  return q.map((row) => {
    const best = Math.max(...row);
    return row.findIndex((v) => v >= best - tolerance);
  });
}

function tieTolerance(value) {
  let largest = 0;
  for (const v of value) largest = Math.max(largest, Math.abs(v));
  return Math.max(TIE_TOLERANCE, 64 * EPS * largest);
}

function qValues(trans, rew, gamma, value) {
  return rew.map((row, s) => row.map((r, a) => r + gamma * value[trans[s][a]]));
}

function sameArray(a, b) {
  return a.length === b.length && a.every((x, i) => x === b[i]);
}

/** The lab's policy iteration, eq. (4), exactly as Python's: eq. (4)'s sweeps from V = 0 until the
 * policy stays, then Howard's rounds on exact values with strict improvements only.
 * Returns {policy, value}. */
export function policyIteration(trans, rew, gamma, { tol = 1e-10, maxIterations = 100000 } = {}) {
  const n = trans.length;
  rew = checkRewards(rew, n, trans[0].length);
  gamma = checkGamma(gamma);
  let largest = 0;
  for (const row of rew) for (const r of row) largest = Math.max(largest, Math.abs(r));
  if (!(largest / (1 - gamma) <= MAX_VALUE_SCALE)) {
    throw new LabInputError(`rewards up to ${largest} with gamma ${gamma} overflow: scale them down`);
  }
  let value = new Array(n).fill(0);
  let policy = new Array(n).fill(-1);
  for (let k = 0; k < Math.min(maxIterations, 16 + n); k++) {
    const improved = greedy(qValues(trans, rew, gamma, value), tieTolerance(value));
    if (sameArray(improved, policy)) break;
    policy = improved;
    value = policy.map((a, s) => rew[s][a] + gamma * value[trans[s][a]]);
  }
  for (let k = 0; k < maxIterations; k++) {
    const exact = evaluate(policy, trans, rew, gamma);
    const q = qValues(trans, rew, gamma, exact);
    const slack = Math.max(tol, tieTolerance(exact));
    const gain = q.map((row, s) => Math.max(...row) - row[policy[s]]);
    if (Math.max(...gain) <= slack) return { policy, value: exact };
    const better = greedy(q, slack);
    policy = policy.map((a, s) => (gain[s] > slack ? better[s] : a));
  }
  throw new Error(`policy iteration did not converge in ${maxIterations} rounds`);
}

/** The exact discounted values of a deterministic policy: (I - gamma P) v = r, the states on the
 * policy's cycles solved together, the others back from the cycles. */
export function evaluate(policy, trans, rew, gamma) {
  const n = trans.length;
  const following = policy.map((a, s) => trans[s][a]);
  const reward = policy.map((a, s) => rew[s][a]);
  let ahead = following.slice();
  for (let k = 0; k < n.toString(2).length; k++) ahead = ahead.map((s) => ahead[s]);
  const known = new Array(n).fill(false);
  for (const s of ahead) known[s] = true;
  const cycle = [];
  for (let s = 0; s < n; s++) if (known[s]) cycle.push(s);
  const position = new Array(n).fill(-1);
  cycle.forEach((s, i) => { position[s] = i; });
  const m = cycle.length;
  const system = Array.from({ length: m }, (_, i) => {
    const row = new Array(m).fill(0);
    row[i] = 1;
    return row;
  });
  cycle.forEach((s, i) => { system[i][position[following[s]]] -= gamma; });
  const solved = solve(system, cycle.map((s) => reward[s]));
  const value = new Array(n).fill(0);
  cycle.forEach((s, i) => { value[s] = solved[i]; });
  while (!known.every(Boolean)) {
    const ready = known.map((k, s) => !k && known[following[s]]);
    ready.forEach((r, s) => { if (r) value[s] = reward[s] + gamma * value[following[s]]; });
    ready.forEach((r, s) => { if (r) known[s] = true; });
  }
  return value;
}

/** a x = b by Gaussian elimination with partial pivoting (a small dense system). */
function solve(a, b) {
  const n = b.length;
  const m = a.map((row, i) => [...row, b[i]]);
  for (let col = 0; col < n; col++) {
    let pivot = col;
    for (let r = col + 1; r < n; r++) if (Math.abs(m[r][col]) > Math.abs(m[pivot][col])) pivot = r;
    [m[col], m[pivot]] = [m[pivot], m[col]];
    for (let r = col + 1; r < n; r++) {
      const f = m[r][col] / m[col][col];
      if (f !== 0) for (let c = col; c <= n; c++) m[r][c] -= f * m[col][c];
    }
  }
  const x = new Array(n).fill(0);
  for (let r = n - 1; r >= 0; r--) {
    let s = m[r][n];
    for (let c = r + 1; c < n; c++) s -= m[r][c] * x[c];
    x[r] = s / m[r][r];
  }
  return x;
}

// -- gait cycles and names (mjwalker.lab.cycles, mjwalker.lab.gaits) ----------------------------

export function rollout(policy, trans, start, steps) {
  const states = [start];
  let state = start;
  for (let k = 0; k < steps; k++) {
    state = trans[state][policy[state]];
    states.push(state);
  }
  return states;
}

/** The cycle a deterministic policy settles into from start: {prefix, cycle, actions,
 * rewardPerStep} (NaN without a reward matrix). */
export function gaitCycle(policy, trans, start = 0, rew = null) {
  const states = rollout(policy, trans, start, trans.length);
  let firstRepeat = 1;
  while (!states.slice(0, firstRepeat).includes(states[firstRepeat])) firstRepeat++;
  const cycleStart = states.indexOf(states[firstRepeat]);
  const cycle = states.slice(cycleStart, firstRepeat);
  const actions = cycle.map((s) => policy[s]);
  const rewardPerStep = rew === null ? NaN
    : cycle.reduce((sum, s, i) => sum + rew[s][actions[i]], 0) / cycle.length;
  return { prefix: states.slice(0, cycleStart), cycle, actions, rewardPerStep };
}

/** "an 8-step gait", "a 4-step gait", as Python's text.a_or_an writes them. */
export function aOrAn(text) {
  const whole = /^\d*/.exec(text)[0];
  return `${whole.startsWith('8') || whole === '11' || whole === '18' ? 'an' : 'a'} ${text}`;
}

const pairsKey = (pairs) => pairs.map(([s, a]) => `${s}:${a}`).sort().join(',');

/** A gait's name as mjwalker.lab.gaits.gait_name gives it, from lab.json's known gaits. */
export function gaitName(lab, gait) {
  const key = pairsKey(gait.cycle.map((s, i) => [s, gait.actions[i]]));
  const known = lab.gaits.known.find((g) => pairsKey(g.pairs) === key);
  return known ? known.name : aOrAn(`${gait.cycle.length}-step gait`);
}

/** The gait in the table's moves, as mjwalker.lab.gaits.story tells it. */
export function story(lab, gait) {
  const moves = gait.cycle.map((s, i) => lab.table.moves[s][gait.actions[i]]);
  const rotations = moves.map((_, k) => [...moves.slice(k), ...moves.slice(0, k)]);
  const name = gaitName(lab, gait);
  const reference = lab.gaits.told[name];
  let told;
  if (reference && rotations.some((r) => sameArray(r, reference))) told = reference;
  else told = moves.length ? rotations[gait.cycle.indexOf(Math.min(...gait.cycle))] : moves;
  return `${name}: ${told.map((m) => lab.gaits.move_words[m]).join(', ')}`;
}

// -- seeded randomness and Q-learning (mjwalker.lab.qlearning) -----------------------------------

/** A seeded PRNG (xoshiro128**, seeded by splitmix32): random() in [0, 1) with 53 bits,
 * integer(n) in 0..n-1. Not numpy's stream: a seed gives the same run in every browser. */
export class Random {
  constructor(seed = 0) {
    let x = seed >>> 0;
    const next = () => {
      x = (x + 0x9e3779b9) >>> 0;
      let z = x;
      z = Math.imul(z ^ (z >>> 16), 0x85ebca6b) >>> 0;
      z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
      return (z ^ (z >>> 16)) >>> 0;
    };
    this.s = new Uint32Array([next(), next(), next(), next()]);
  }

  uint32() {
    const s = this.s;
    const result = Math.imul(rotl(Math.imul(s[1], 5) >>> 0, 7), 9) >>> 0;
    const t = (s[1] << 9) >>> 0;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 11);
    return result;
  }

  random() {
    return ((this.uint32() >>> 5) * 67108864 + (this.uint32() >>> 6)) / 9007199254740992;
  }

  integer(n) {
    return Math.floor(this.random() * n);
  }
}

function rotl(x, k) {
  return ((x << k) | (x >>> (32 - k))) >>> 0;
}

/** Epsilon at step t of a run of `steps`, as np.linspace(epsilon, final, steps) gives it, or the
 * constant epsilon. */
export function exploreRate(epsilon, final, steps, t) {
  if (final === null || final === undefined || steps === 1) return epsilon;
  const step = (final - epsilon) / (steps - 1);
  if (step === 0) return epsilon;
  return t === steps - 1 ? final : t * step + epsilon;
}

/** Q-learning, eq. (6), one step at a time (the page's live learning): each step explores with
 * probability epsilon (a random action), else takes the greedy action (ties broken at random),
 * then Q(s,a) += eta [r + gamma max Q(s',.) - Q(s,a)]. The env has .state and go(a) ->
 * [state, reward]. Three seeded streams draw exploring, the random action and the tie break. */
export class QLearner {
  constructor(env, { eta = 0.5, gamma = 0.9, epsilon = 0.3, epsilonFinal = null, q0 = 0,
    seed = 0, steps = null, nStates = env.nStates ?? 16, nActions = env.nActions ?? 4 } = {}) {
    this.env = env;
    this.nStates = nStates;
    this.nActions = nActions;
    this.eta = checkEta(eta);
    this.gamma = checkGamma(gamma);
    this.epsilon = checkEpsilon(epsilon);
    this.epsilonFinal = epsilonFinal === null ? null : checkEpsilon(epsilonFinal);
    this.steps = steps; // the run's length, for epsilon falling to epsilonFinal
    this.q0 = checkReal(q0, 'q0', -1e6, 1e6);
    this.limit = MAX_VALUE_SCALE * (1 - this.gamma);
    this.seed(seed);
    this.resetQ();
  }

  seed(seed) {
    seed = Math.trunc(checkReal(seed, 'seed', 0, 2 ** 32 - 1));
    this.exploreRng = new Random(seed);
    this.actionRng = new Random(seed ^ 0x5bd1e995);
    this.tieRng = new Random(seed ^ 0x1b873593);
  }

  resetQ() {
    this.Q = Array.from({ length: this.nStates }, () => new Array(this.nActions).fill(this.q0));
    this.t = 0;
    this.rewards = [];
  }

  set(changes) { // the live controls: {epsilon, eta, gamma}; a bad value changes nothing
    const next = {};
    if ('epsilon' in changes) next.epsilon = checkEpsilon(changes.epsilon);
    if ('eta' in changes) next.eta = checkEta(changes.eta);
    if ('gamma' in changes) next.gamma = checkGamma(changes.gamma);
    Object.assign(this, next);
    this.limit = MAX_VALUE_SCALE * (1 - this.gamma);
  }

  rate() {
    return this.steps === null ? this.epsilon
      : exploreRate(this.epsilon, this.epsilonFinal, this.steps, Math.min(this.t, this.steps - 1));
  }

  /** One step: {state, action, reward, nextState, explored}. */
  step() {
    const state = this.env.state;
    const row = this.Q[state];
    const explored = this.exploreRng.random() < this.rate();
    const randomAction = this.actionRng.integer(this.nActions);
    const tieBreak = this.tieRng.random();
    let action;
    if (explored) {
      action = randomAction;
    } else {
      const best = Math.max(...row);
      const ties = [];
      for (let a = 0; a < row.length; a++) if (row[a] === best) ties.push(a);
      action = ties[Math.floor(tieBreak * ties.length)];
    }
    const [nextState, reward] = this.env.go(action);
    if (!Number.isInteger(nextState) || nextState < 0 || nextState >= this.nStates ||
        !(Math.abs(reward) <= this.limit)) {
      throw new LabInputError(`go(${action}) returned (${nextState}, ${reward})`);
    }
    row[action] += this.eta * (reward + this.gamma * Math.max(...this.Q[nextState]) - row[action]);
    this.t += 1;
    this.rewards.push(reward);
    return { state, action, reward, nextState, explored };
  }

  run(n) {
    for (let k = 0; k < n; k++) this.step();
    return this;
  }

  get policy() {
    return greedy(this.Q);
  }

  /** Reward per step over the last `window` steps, one point per step. */
  rewardRate(window = 100) {
    const out = [];
    let sum = 0;
    this.rewards.forEach((r, t) => {
      sum += r;
      if (t >= window) sum -= this.rewards[t - window];
      out.push(sum / Math.min(t + 1, window));
    });
    return out;
  }
}

/** Q-learning for `steps` actions on env: {Q, policy, rewards}. */
export function qLearning(env, steps, options = {}) {
  const learner = new QLearner(env, { ...options, steps });
  learner.run(steps);
  return { Q: learner.Q, policy: learner.policy, rewards: learner.rewards, learner };
}

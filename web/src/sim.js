// The MuJoCo body with the lab's interface, on MuJoCo's WebAssembly build (@mujoco/mujoco, the
// version Python pins): reset(state) and go(a) -> [state, reward], as mjwalker.physics.sim's
// WalkerSim does them, step for step.
//
// What it runs on comes from lab.json and each body's compiled model (BODY.mjb), exported by
// Python (mjwalker web --export); what it implements is pinned to Python by tests/test_web.py:
// the rest state (mjwalker.physics.measure.Body.rest_in), the control schedule (mjwalker.lab.poses
// .ease_schedule, mjwalker.physics.action.move_controls), the reading and its discretisation
// (Body.reading, Layout.discretise), the fall rule, the reward (mjwalker.physics.rules) and each
// action's energy, flight, peak acceleration and slip (mjwalker.physics.measure.action_physics).
//
// Every wrapped MuJoCo object is deleted once; typed-array views (d.qpos, ...) are read afresh
// each time, as they detach when the WASM heap grows.

import { checkAction, checkState, decode, LabInputError } from './lab.js';

const BASE = new URL('../', import.meta.url); // web/

/** MuJoCo's WASM module (the single-threaded build), loaded once. */
let loading = null;
export function loadMujoco() {
  loading ??= import('@mujoco/mujoco').then((module) => module.default());
  return loading;
}

/** lab.json and a reader of the exported files, from web/data (or `base`): fetch in a browser,
 * the file system in Node. */
export async function loadLab(base = new URL('data/', BASE)) {
  base = new URL(base);
  let read;
  if (base.protocol === 'file:') {
    const fs = await import('node:fs/promises');
    read = async (name) => new Uint8Array(await fs.readFile(new URL(name, base)));
  } else {
    read = async (name) => {
      const response = await fetch(new URL(name, base));
      if (!response.ok) throw new Error(`${name}: ${response.status} ${response.statusText}`);
      return new Uint8Array(await response.arrayBuffer());
    };
  }
  const lab = JSON.parse(new TextDecoder().decode(await read('lab.json')));
  if (lab.format !== 1) throw new Error(`lab.json format ${lab.format}: this page reads format 1`);
  return { lab, read };
}

/** Python's round(): to the nearest integer, halves to even. */
export function pyRound(x) {
  const r = Math.round(x);
  return Math.abs(x % 1) === 0.5 && r % 2 !== 0 ? r - 1 : r;
}

/** How an action is stepped (mjwalker.physics.action.action_steps): chunks target updates chunk
 * steps apart, then a hold. */
export function actionSteps(lab, actionTime, timestep) {
  const { ease_fraction: easeFraction, control_period: controlPeriod } = lab.action;
  const chunk = Math.max(1, pyRound(controlPeriod / timestep));
  const plan = (total) => {
    const chunks = Math.floor(pyRound(easeFraction * total) / chunk);
    return { chunk, chunks, hold: total - chunk * chunks, total };
  };
  const steps = plan(pyRound(actionTime / timestep));
  if (steps.chunks < 2 || steps.hold < 1) {
    throw new LabInputError(`action_time ${actionTime} s is too short to ease a leg at a ` +
      `${timestep * 1e3} ms physics step`);
  }
  return steps;
}

// -- leg shapes (mjwalker.lab.poses) --------------------------------------------------------------

const isUp = (pose) => pose === 1 || pose === 2;
const isForward = (pose) => pose === 2 || pose === 3;

/** A leg shape from lab.json: poseGeometry(pose), jointTargets(a, b) and poseOf(angles). */
export function legShape(lab, shape) {
  if (shape.kind === 'linked') {
    const g = lab.linked_leg;
    const downBend = (legAngle) =>
      Math.acos(g.stand_height / (2 * g.link_length * Math.cos(legAngle)));
    return {
      nJoints: 2,
      poseGeometry: (pose) => [isForward(pose) ? g.leg_angle : -g.leg_angle, isUp(pose) ? 1 : 0],
      jointTargets(legAngle, up) {
        const down = downBend(legAngle);
        const bend = down + up * (g.up_bend - down);
        return [legAngle + bend, -2.0 * bend];
      },
      poseOf(angles) {
        const bend = -angles[1] / 2.0;
        const legAngle = angles[0] - bend;
        const up = bend > g.up_threshold;
        if (legAngle > 0) return up ? 2 : 3;
        return up ? 1 : 0;
      },
    };
  }
  const t = shape.targets; // poses 0..3, each one angle per joint
  return {
    nJoints: shape.n_joints,
    poseGeometry: (pose) => [isForward(pose) ? 1 : 0, isUp(pose) ? 1 : 0],
    jointTargets(forward, up) {
      return t[0].map((_, j) => {
        const back = (1 - up) * t[0][j] + up * t[1][j];
        const ahead = (1 - up) * t[3][j] + up * t[2][j];
        return (1 - forward) * back + forward * ahead;
      });
    },
    poseOf(angles) {
      let best = 0;
      let bestDistance = Infinity;
      t.forEach((targets, pose) => {
        let distance = 0;
        targets.forEach((x, j) => { distance += (x - angles[j]) ** 2; });
        if (distance < bestDistance) { best = pose; bestDistance = distance; }
      });
      return best;
    },
  };
}

const ease = (x) => 0.5 - 0.5 * Math.cos(Math.PI * x);
const clip01 = (x) => Math.min(Math.max(x, 0), 1);

function isSweep(lab, slide) {
  const sweep = lab.slides.sweep;
  return Object.keys(sweep).every((key) => sweep[key] === slide[key]);
}

/** The (chunks, nJoints) joint targets easing a leg from one pose to another along a cosine ramp
 * (mjwalker.lab.poses.ease_schedule); slide: a slide design of lab.slides, or null. */
export function easeSchedule(lab, startPose, endPose, chunks, slide, leg) {
  const [th0, up0] = leg.poseGeometry(startPose);
  const [th1, up1] = leg.poseGeometry(endPose);
  const rows = [];
  if (slide === null || isSweep(lab, slide)) {
    for (let k = 1; k <= chunks; k++) {
      const w = 0.5 - 0.5 * Math.cos((Math.PI * k) / chunks);
      rows.push(leg.jointTargets(th0 + (th1 - th0) * w, up0 + (up1 - up0) * w));
    }
    return rows;
  }
  for (let k = 1; k <= chunks; k++) {
    const fraction = k / chunks;
    const w = ease(clip01((fraction - slide.sweep_start) / (slide.sweep_end - slide.sweep_start)));
    const r = ease(clip01(Math.min(fraction, 1.0 - fraction) / slide.ramp));
    rows.push(leg.jointTargets(th0 + (th1 - th0) * w, up0 + (up1 - up0) * w + slide.lift * r));
  }
  return rows;
}

// -- the physics figures of an action (mjwalker.physics.measure) ----------------------------------

/** {energy, flight, peak_accel, slip} of a sensor log (steps rows of nsensordata). */
export function actionPhysics(lab, body, log, steps, dt) {
  const ns = body.sizes.nsensordata;
  const at = body.log;
  const row = (t, col) => log[t * ns + col];
  // positive work: each actuator's power summed over CONTROL_PERIOD windows, its positive part
  const n = Math.max(1, pyRound(lab.action.control_period / dt));
  let energy = 0;
  for (let start = 0; start < steps; start += n) {
    for (let j = 0; j < at.force.length; j++) {
      let sum = 0;
      for (let t = start; t < Math.min(start + n, steps); t++) {
        sum += row(t, at.force[j]) * row(t, at.speed[j]);
      }
      energy += Math.max(sum, 0);
    }
  }
  energy *= dt;
  let airborne = 0;
  for (let t = 0; t < steps; t++) {
    if (!at.touch.some((col) => row(t, col) > 0)) airborne++;
  }
  // peak: the largest change between ACCEL_WINDOW means of the torso's velocity, per second
  const w = Math.max(1, pyRound(lab.action.accel_window / dt));
  const windows = Math.floor(steps / w);
  let peak = 0;
  let previous = null;
  for (let k = 0; k < windows; k++) {
    const sum = at.torso_velocity.map((col) => {
      let s = 0;
      for (let t = k * w; t < (k + 1) * w; t++) s += row(t, col);
      return s;
    });
    if (previous) {
      const change = sum.map((s, i) => (s - previous[i]) / w);
      peak = Math.max(peak, Math.sqrt(change.reduce((a, c) => a + c * c, 0)));
    }
    previous = sum;
  }
  const slip = body.index.feet.map((_, foot) => {
    const [vx, vy] = at.foot_velocity[foot];
    const [wx, wy] = at.foot_spin[foot];
    const radius = body.index.foot_radius[foot];
    let path = 0;
    for (let t = 0; t < steps; t++) {
      if (row(t, at.touch[foot]) > 0) {
        path += Math.sqrt((row(t, vx) - radius * row(t, wy)) ** 2 +
          (row(t, vy) + radius * row(t, wx)) ** 2);
      }
    }
    return path * dt;
  });
  return { energy, flight: airborne / steps, peak_accel: peak / (w * dt), slip };
}

/** The torso's (roll, pitch, yaw, tilt) of a unit quaternion (w, x, y, z). */
export function orientation(w, x, y, z) {
  return [
    Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
    Math.asin(Math.max(-1.0, Math.min(1.0, 2 * (w * y - z * x)))),
    Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)),
    Math.acos(Math.max(-1.0, Math.min(1.0, 1 - 2 * (x * x + y * y)))),
  ];
}

function majority(poses) {
  let best = poses[0];
  let count = 0;
  for (const pose of poses) {
    const c = poses.filter((p) => p === pose).length;
    if (c > count) { best = pose; count = c; }
  }
  return best;
}

// -- the sim --------------------------------------------------------------------------------------

/** The MuJoCo body with the lab's interface (mjwalker.physics.sim.WalkerSim): reset(state),
 * go(a) -> [state, reward], last (the transition's figures). Make it with WalkerSim.create. */
export class WalkerSim {
  /** A sim of body `bodyName` of lab.json, its model read with `read` (loadLab's): the compiled
   * binary (format 'mjb', bit for bit Python's) or the MJCF text ('xml'). */
  static async create({ mujoco, lab, read, body = 'biped', state = 0, settings = {},
    format = 'mjb', seed = 0 } = {}) {
    mujoco ??= await loadMujoco();
    if (!lab || !read) ({ lab, read } = await loadLab());
    if (!(body in lab.bodies)) {
      throw new LabInputError(`unknown body ${body}: use one of ${lab.body_names.join(', ')}`);
    }
    const entry = lab.bodies[body];
    const name = format === 'xml' ? entry.scene : entry.model;
    return new WalkerSim(mujoco, lab, entry, await read(name), format, { state, settings, seed });
  }

  constructor(mujoco, lab, body, bytes, format, { state = 0, settings = {}, seed = 0 } = {}) {
    this.mj = mujoco;
    this.lab = lab;
    this.body = body;
    this.nStates = body.n_states;
    this.nActions = body.n_actions;
    this.model = loadModel(mujoco, body.name, bytes, format);
    this.data = new mujoco.MjData(this.model);
    this.shapes = body.legs.map((leg) => legShape(lab, leg.shape));
    this.groupShape = body.groups.map((group) => this.shapes[group[0]]);
    this.stateKind = mujoco.mjtState.mjSTATE_INTEGRATION.value;
    this.stateBuffer = new mujoco.DoubleBuffer(mujoco.mj_stateSize(this.model, this.stateKind));
    this.nominal = this.copyNominal();
    this.noiseSeed = seed;
    this.startState = checkState(state, this.nStates);
    this.observer = null;
    this.configure(settings);
  }

  /** Free the WASM objects; the sim is unusable afterwards. */
  delete() {
    this.stateBuffer.delete();
    this.data.delete();
    this.model.delete();
    this.model = this.data = this.stateBuffer = null;
  }

  copyNominal() {
    const m = this.model;
    const opt = m.opt;
    try {
      return {
        timestep: opt.timestep,
        gravity: Array.from(opt.gravity),
        geom_friction: Float64Array.from(m.geom_friction),
        body_mass: Float64Array.from(m.body_mass),
        body_inertia: Float64Array.from(m.body_inertia),
        actuator_gainprm: Float64Array.from(m.actuator_gainprm),
        actuator_biasprm: Float64Array.from(m.actuator_biasprm),
      };
    } finally {
      opt.delete();
    }
  }

  /** Change settings (lab.json's SimSettings fields by name: action_time, fall_penalty, slide,
   * timestep, friction, torso_mass_scale, leg_mass_scale, kp_scale, slope, joint_noise, the
   * reward weights, table_reward) and reset into the start state. */
  configure(changes = {}) {
    const defaults = this.lab.settings;
    const unknown = Object.keys(changes).filter((key) => !(key in defaults));
    if (unknown.length) {
      throw new LabInputError(`unknown setting ${unknown[0]}: use one of ` +
        `${Object.keys(defaults).join(', ')}`);
    }
    const settings = { ...defaults, ...(this.settings ?? {}), ...changes, body: this.body.name };
    if (!(settings.slide in this.lab.slides)) {
      throw new LabInputError(`slide ${settings.slide}: use one of ` +
        `${Object.keys(this.lab.slides).join(', ')}`);
    }
    const steps = actionSteps(this.lab, settings.action_time,
      settings.timestep ?? this.nominal.timestep);
    this.settings = settings;
    this.steps = steps;
    this.setPhysics();
    this.rested = new Map();
    this.noise = gaussian(this.noiseSeed);
    this.log = new Float64Array(steps.total * this.body.sizes.nsensordata);
    this.reset();
  }

  /** The physics variations of the settings, each relative to the model as loaded
   * (mjwalker.physics.model.set_physics). */
  setPhysics() {
    const { mj, model: m, nominal, settings, body } = this;
    const opt = m.opt;
    try {
      opt.timestep = settings.timestep ?? nominal.timestep;
      this._timestep = opt.timestep;
      const tilt = (settings.slope * Math.PI) / 180;
      const g = Math.hypot(...nominal.gravity);
      opt.gravity.set([-g * Math.sin(tilt), 0.0, -g * Math.cos(tilt)]);
    } finally {
      opt.delete();
    }
    const friction = m.geom_friction;
    for (const name of body.index.friction_geoms) {
      const id = mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM.value, name);
      friction[3 * id] = settings.friction ?? nominal.geom_friction[3 * id];
    }
    const scales = [[body.torso, settings.torso_mass_scale],
      ...body.legs.flatMap((leg) => leg.links.map((link) => [link, settings.leg_mass_scale]))];
    const mass = m.body_mass;
    const inertia = m.body_inertia;
    for (const [name, scale] of scales) {
      const id = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY.value, name);
      mass[id] = nominal.body_mass[id] * scale;
      for (let k = 0; k < 3; k++) inertia[3 * id + k] = nominal.body_inertia[3 * id + k] * scale;
    }
    const gain = m.actuator_gainprm;
    const bias = m.actuator_biasprm;
    const stride = gain.length / m.nu;
    for (let u = 0; u < m.nu; u++) {
      gain[u * stride] = nominal.actuator_gainprm[u * stride] * settings.kp_scale;
      bias[u * stride + 1] = nominal.actuator_biasprm[u * stride + 1] * settings.kp_scale;
    }
  }

  get timestep() { // kept: reading model.opt allocates on the WASM heap, even when deleted
    return this._timestep;
  }

  /** Sim seconds per action as stepped. */
  get actionTime() {
    return this.steps.total * this.timestep;
  }

  get state() {
    return this._state;
  }

  // -- measurements (mjwalker.physics.measure.Body) ----------------------------------------------

  xPosition() {
    return this.data.qpos[this.body.index.rootx] + this.body.index.torso_origin[0];
  }

  torsoZ() {
    return this.data.qpos[this.body.index.rootz] + this.body.index.torso_origin[2];
  }

  yPosition() {
    const { rooty } = this.body.index;
    return rooty === null ? 0.0 : this.data.qpos[rooty];
  }

  orientation() {
    const { root_quat: quat, pitch } = this.body.index;
    const qpos = this.data.qpos;
    if (quat !== null) return orientation(qpos[quat], qpos[quat + 1], qpos[quat + 2], qpos[quat + 3]);
    if (pitch !== null) return [0.0, qpos[pitch], 0.0, Math.abs(qpos[pitch])];
    return [0.0, 0.0, 0.0, 0.0];
  }

  jointAngles() {
    const qpos = this.data.qpos;
    return this.body.index.leg_qpos.map((i) => qpos[i]);
  }

  /** Which feet touch the floor, and whether the torso does (from the contacts). */
  floorContacts() {
    const { floor, feet, torso_geom: torso } = this.body.index;
    const touching = new Set();
    const ncon = this.data.ncon;
    const contacts = this.data.contact;
    try {
      for (let i = 0; i < ncon; i++) {
        const contact = contacts.get(i);
        const g1 = contact.geom1;
        const g2 = contact.geom2;
        contact.delete();
        if (g1 === floor || g2 === floor) { touching.add(g1); touching.add(g2); }
      }
    } finally {
      contacts.delete();
    }
    return [feet.map((foot) => touching.has(foot)), touching.has(torso)];
  }

  physicalPoses(angles) {
    let j = 0;
    return this.shapes.map((shape) => {
      const pose = shape.poseOf(angles.slice(j, j + shape.nJoints));
      j += shape.nJoints;
      return pose;
    });
  }

  /** The table state of a joint-angle reading (Layout.discretise). */
  discretise(angles) {
    const legs = this.physicalPoses(angles);
    const poses = this.body.groups.map((group) => majority(group.map((leg) => legs[leg])));
    return poses.reduce((state, pose, leg) => state + pose * 4 ** leg, 0);
  }

  split(angles) {
    const legs = this.physicalPoses(angles);
    return this.body.groups.some((group) => new Set(group.map((leg) => legs[leg])).size > 1);
  }

  reading() {
    const [feet, torsoContact] = this.floorContacts();
    const angles = this.jointAngles();
    const x = this.xPosition();
    const z = this.torsoZ();
    const fall = this.body.fall;
    if (this.body.root === 'rail') {
      const down = z < fall.height || torsoContact;
      return { x_position: x, torso_z: z, joint_angles: angles, foot_contacts: feet,
        torso_contact: torsoContact, y_position: 0.0, roll: 0.0, pitch: 0.0, yaw: 0.0, tilt: 0.0,
        split: false, down };
    }
    const [roll, pitch, yaw, tilt] = this.orientation();
    return { x_position: x, torso_z: z, joint_angles: angles, foot_contacts: feet,
      torso_contact: torsoContact, y_position: this.yPosition(), roll, pitch, yaw, tilt,
      split: this.split(angles), down: z < fall.height || torsoContact || tilt > fall.tilt };
  }

  /** The state read from joint angles, with the settings' reading noise (seeded, not numpy's). */
  readState(angles) {
    const noise = this.settings.joint_noise;
    return this.discretise(noise ? angles.map((a) => a + noise * this.noise()) : angles);
  }

  // -- reset (WalkerSim.reset, Body.rest_in) -----------------------------------------------------

  putInPose(state) {
    const { mj, model: m, data: d, body } = this;
    const { index } = body;
    const targets = body.state_targets[state];
    const qpos = d.qpos;
    const ctrl = d.ctrl;
    index.leg_qpos.forEach((i, j) => { qpos[i] = targets[j]; });
    index.leg_ctrl.forEach((i, j) => { ctrl[i] = targets[j]; });
    qpos[index.rootx] = 0.0;
    qpos[index.rootz] = 0.0;
    if (body.free) {
      qpos[index.rooty] = 0.0;
      qpos.set([1.0, 0.0, 0.0, 0.0], index.root_quat);
    }
    if (index.pitch !== null) qpos[index.pitch] = 0.0;
    mj.mj_kinematics(m, d);
    const xpos = d.geom_xpos;
    const lowest = Math.min(...index.feet.map((foot, k) => xpos[3 * foot + 2] - index.foot_radius[k]));
    d.qpos[index.rootz] = -lowest;
  }

  restIn(state) {
    const { mj, model: m, data: d, body } = this;
    mj.mj_resetData(m, d);
    this.putInPose(state);
    const settle = pyRound(this.lab.action.settle_time / this.timestep);
    for (let k = 0; k < settle; k++) mj.mj_step(m, d);
    const x = this.xPosition();
    d.qpos[body.index.rootx] -= x;
    if (body.free) {
      const y = this.yPosition();
      d.qpos[body.index.rooty] -= y;
    }
    d.time = 0.0;
    mj.mj_forward(m, d);
    mj.mj_getState(m, d, this.stateBuffer, this.stateKind);
    return Float64Array.from(this.stateBuffer.GetView());
  }

  /** Put the body into `state` (default: the start state) at rest on the floor at x = 0. */
  reset(state = null) {
    state = checkState(state ?? this.startState, this.nStates);
    const { mj, model: m, data: d } = this;
    if (!this.rested.has(state)) this.rested.set(state, this.restIn(state));
    mj.mj_resetData(m, d);
    mj.mj_setState(m, d, this.rested.get(state), this.stateKind);
    mj.mj_forward(m, d);
    this._state = state;
    this.fault = '';
    this.last = null;
    return state;
  }

  // -- acting (mjwalker.physics.action.take_action) ---------------------------------------------

  /** The (chunks, nJoints) joint targets of table leg `leg`'s move, as the settings' slide design
   * moves a sliding leg. */
  schedule(state, action) {
    const [leg, start, end] = this.body.leg_moves[state][action];
    const slide = this.body.moves[state][action] === 'SLIDE' ? this.lab.slides[this.settings.slide]
      : null;
    return { leg, schedule: easeSchedule(this.lab, start, end, this.steps.chunks, slide,
      this.groupShape[leg]) };
  }

  /** Take action `a` from the current state: [nextState, reward]; `last` holds the transition.
   * `observer`, when set, is called as observer(step, data) after each physics step (the page
   * records frames with it; it must not change the data). */
  go(a) {
    checkAction(a, this.nActions);
    if (this.fault) throw new Error(`the last action failed (${this.fault}): reset() the sim first`);
    const { mj, model: m, data: d, steps, body } = this;
    const state = this._state;
    const { leg, schedule } = this.schedule(state, a);
    const columns = body.index.group_ctrl[leg];
    const nJoints = schedule[0].length;
    const before = this.reading();
    const ns = body.sizes.nsensordata;
    const log = this.log;
    let row = 0;
    const advance = (targets, n) => {
      const ctrl = d.ctrl;
      columns.forEach((col, k) => { ctrl[col] = targets[k % nJoints]; });
      const observer = this.observer;
      for (let k = 0; k < n; k++) {
        mj.mj_step(m, d);
        log.set(d.sensordata, ns * row++);
        if (observer) observer(row, d);
      }
    };
    for (const targets of schedule) advance(targets, steps.chunk);
    advance(schedule[schedule.length - 1], steps.hold);
    this.fault = this.physicsFault();
    if (this.fault) throw new Error(`${this.fault}: reset() the sim`);
    const after = this.reading();
    const next = this.readState(after.joint_angles);
    const physics = actionPhysics(this.lab, body, log, steps.total, this.timestep);
    this.last = this.describe(state, a, before, after, next, physics);
    this._state = next;
    return [next, this.last.reward];
  }

  /** What is physically wrong with the body now ('' when nothing): MuJoCo warnings, NaN, or the
   * torso outside the arena (mjwalker.physics.measure.physics_fault). */
  physicsFault() {
    const warnings = this.data.warning;
    const warned = [];
    try {
      for (let i = 0; i < warnings.size(); i++) {
        const stat = warnings.get(i); // a copy, deleted; the vector is the data's own
        if (stat.number > 0) warned.push(i);
        stat.delete();
      }
    } finally {
      // not warnings.delete(): it frees the data's own vector (a crash)
    }
    if (warned.length) return `MuJoCo warned (warning ${warned.join(', ')})`;
    const x = this.xPosition();
    const z = this.torsoZ();
    if (!Number.isFinite(x) || !Number.isFinite(z)) return 'the state holds NaN or inf';
    const [low, high] = this.lab.action.arena;
    if (!(low < x && x < high)) return `the torso walked out of the arena (x=${x.toFixed(0)} m)`;
    if (!(z > 0.0 && z < 2.0)) return `the torso left the arena (z=${z.toFixed(2)} m)`;
    return '';
  }

  describe(state, action, before, after, next, physics) {
    const s = this.settings;
    const dx = after.x_position - before.x_position;
    const fell = after.down && !before.down;
    const forward = s.forward_reward_weight * dx;
    const fall = fell ? -s.fall_penalty : 0.0;
    const energy = -s.energy_cost_weight * physics.energy;
    const flight = -s.flight_cost_weight * physics.flight;
    const total = forward + fall + energy + flight;
    const table = s.table_reward;
    return {
      state,
      action,
      next_state: next,
      expected: this.body.trans[state][action],
      move: this.body.moves[state][action],
      dx,
      x_position: after.x_position,
      torso_z: after.torso_z,
      fell,
      fallen: after.down,
      foot_contacts: after.foot_contacts,
      torso_contact: after.torso_contact,
      reward: table ? table[state][action] : total,
      ...physics,
      reward_forward: forward,
      reward_fall: fall,
      reward_energy: energy,
      reward_flight: flight,
      y_position: after.y_position,
      roll: after.roll,
      pitch: after.pitch,
      yaw: after.yaw,
      tilt: after.tilt,
      split: after.split,
      reward_sim: total,
      reward_source: table ? 'table' : 'sim',
    };
  }
}

function loadModel(mujoco, name, bytes, format) {
  if (format === 'xml') return mujoco.MjModel.from_xml_string(new TextDecoder().decode(bytes));
  if (format !== 'mjb') throw new LabInputError(`model format ${format}: use mjb or xml`);
  const folder = '/mjwalker';
  if (!mujoco.FS.analyzePath(folder).exists) mujoco.FS.mkdir(folder);
  const path = `${folder}/${name}.mjb`;
  mujoco.FS.writeFile(path, bytes);
  const vfs = new mujoco.MjVFS();
  try {
    return mujoco.MjModel.from_binary_path(path, vfs);
  } finally {
    vfs.delete();
    mujoco.FS.unlink(path);
  }
}

/** Standard normal draws from a seeded stream (Box-Muller), for the reading noise. */
function gaussian(seed) {
  let x = (seed >>> 0) || 1;
  const uniform = () => {
    x ^= x << 13; x >>>= 0;
    x ^= x >>> 17;
    x ^= x << 5; x >>>= 0;
    return (x + 0.5) / 4294967296;
  };
  return () => Math.sqrt(-2 * Math.log(uniform())) * Math.cos(2 * Math.PI * uniform());
}

/** The 64 pairs from rest (mjwalker.physics.trials.check): one transition per (state, action). */
export function check(sim) {
  const rows = [];
  for (let s = 0; s < sim.nStates; s++) {
    for (let a = 0; a < sim.nActions; a++) {
      sim.reset(s);
      sim.go(a);
      rows.push(sim.last);
    }
  }
  return rows;
}

/** Walk `policy` for `steps` actions from `start` without resets, acting on the sim's own
 * discretised state (mjwalker.physics.trials.walk): {distance, states, actions, dx, falls,
 * agree, forward_pushes, sim_time}. */
export function walk(sim, policy, steps, start = null) {
  let state = sim.reset(start);
  const x0 = sim.xPosition();
  const t0 = sim.data.time;
  const states = [state];
  const actions = [];
  const dx = [];
  let agree = 0;
  let falls = 0;
  let pushes = 0;
  for (let k = 0; k < steps; k++) {
    const action = policy[state];
    pushes += sim.body.moves[state][action] === 'FORWARD_PUSH';
    [state] = sim.go(action);
    agree += state === sim.last.expected && !sim.last.split;
    falls += sim.last.fell;
    states.push(state);
    actions.push(action);
    dx.push(sim.last.dx);
  }
  return { steps, distance: sim.xPosition() - x0, sim_time: sim.data.time - t0, states, actions,
    dx, agree, falls, forward_pushes: pushes };
}

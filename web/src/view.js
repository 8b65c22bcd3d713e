// The body drawn with three.js from the model's geoms (MuJoCo has no mjr_* rendering in WASM):
// one mesh per geom, built once from geom_type, geom_size and the geom's (or its material's) rgba,
// placed each frame from geom_xpos and geom_xmat. MuJoCo's z is up; so is this camera's.

import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

// mjtGeom
const PLANE = 0;
const SPHERE = 2;
const CAPSULE = 3;
const ELLIPSOID = 4;
const CYLINDER = 5;
const BOX = 6;
const DEFAULT_RGBA = [0.5, 0.5, 0.5, 1];
const SKY = 0x9fbfd9;

/** A checker texture like the scenes' floor (builtin="checker", rgb1 0.25 0.3 0.35, rgb2 0.35 0.4
 * 0.45, edge marks 0.6): one square per metre. */
function floorTexture() {
  const canvas = document.createElement('canvas');
  canvas.width = canvas.height = 128;
  const g = canvas.getContext('2d');
  const colour = (r, gr, b) => `rgb(${r * 255}, ${gr * 255}, ${b * 255})`;
  for (let i = 0; i < 2; i++) {
    for (let j = 0; j < 2; j++) {
      g.fillStyle = (i + j) % 2 ? colour(0.35, 0.4, 0.45) : colour(0.25, 0.3, 0.35);
      g.fillRect(64 * i, 64 * j, 64, 64);
    }
  }
  g.strokeStyle = colour(0.6, 0.6, 0.6);
  g.lineWidth = 2;
  g.strokeRect(0, 0, 128, 128);
  const texture = new THREE.CanvasTexture(canvas);
  texture.wrapS = texture.wrapT = THREE.RepeatWrapping;
  texture.colorSpace = THREE.SRGBColorSpace;
  return texture;
}

function geomRgba(model, g) {
  const rgba = Array.from(model.geom_rgba.subarray(4 * g, 4 * g + 4));
  const mat = model.geom_matid[g];
  const isDefault = rgba.every((v, k) => Math.abs(v - DEFAULT_RGBA[k]) < 1e-6);
  if (mat >= 0 && isDefault) return Array.from(model.mat_rgba.subarray(4 * mat, 4 * mat + 4));
  return rgba;
}

function geometry(type, size) {
  const [a, b, c] = size;
  switch (type) {
    case SPHERE: return new THREE.SphereGeometry(a, 24, 16);
    case ELLIPSOID: return new THREE.SphereGeometry(1, 24, 16).scale(a, b, c);
    case CAPSULE: return new THREE.CapsuleGeometry(a, 2 * b, 8, 16).rotateX(Math.PI / 2);
    case CYLINDER: return new THREE.CylinderGeometry(a, a, 2 * b, 24).rotateX(Math.PI / 2);
    case BOX: return new THREE.BoxGeometry(2 * a, 2 * b, 2 * c);
    default: return null; // meshes, height fields, SDFs: not in the lab's bodies
  }
}

/** The 3D view of one canvas: setBody(sim) builds the meshes, update(xpos, xmat) places them,
 * render() draws (on demand: draw() marks it). */
export class View {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(SKY);
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.05, 200);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener('change', () => this.draw());
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x445566, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(1, -2, 4);
    this.scene.add(sun);
    this.meshes = [];
    this.group = new THREE.Group();
    this.scene.add(this.group);
    this.follow = true;
    this.dirty = true;
    this.frames = 0;
    this.resize();
  }

  resize() {
    const { clientWidth: w, clientHeight: h } = this.canvas;
    if (w && h && (this.canvas.width !== w || this.canvas.height !== h)) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / h;
      this.camera.updateProjectionMatrix();
    }
    this.draw();
  }

  /** Build the meshes of sim's model (once per body), and aim the camera as its `view` says
   * (distance, azimuth, elevation in degrees, as Python's videos). */
  setBody(sim) {
    for (const mesh of this.meshes) {
      this.group.remove(mesh);
      mesh.geometry.dispose();
      if (mesh.material.map) mesh.material.map.dispose();
      mesh.material.dispose();
    }
    this.meshes = [];
    const m = sim.model;
    this.torsoBody = sim.body.index.torso_body;
    for (let g = 0; g < m.ngeom; g++) {
      if (m.geom_group[g] > 2) continue; // MuJoCo's viewer shows groups 0-2
      const type = m.geom_type[g];
      const size = Array.from(m.geom_size.subarray(3 * g, 3 * g + 3));
      const [r, gr, b, a] = geomRgba(m, g);
      let mesh;
      if (type === PLANE) {
        // MuJoCo's planes collide everywhere: the floor is drawn 200 m long about the torso
        // (moved in whole checker periods) and as wide as the geom
        const [sx, sy] = [100, size[1] || 100];
        const texture = floorTexture();
        texture.repeat.set(sx, sy);
        mesh = new THREE.Mesh(new THREE.PlaneGeometry(2 * sx, 2 * sy),
          new THREE.MeshLambertMaterial({ map: texture }));
        mesh.userData.plane = true;
      } else {
        const shape = geometry(type, size);
        if (!shape) continue;
        mesh = new THREE.Mesh(shape, new THREE.MeshPhongMaterial({
          color: new THREE.Color().setRGB(r, gr, b, THREE.SRGBColorSpace),
          transparent: a < 1, opacity: a, shininess: 30,
        }));
      }
      mesh.matrixAutoUpdate = false;
      mesh.userData.geom = g;
      this.meshes.push(mesh);
      this.group.add(mesh);
    }
    const [distance, azimuth, elevation] = sim.body.view;
    const torso = sim.data.xpos;
    this.aim(distance, azimuth, elevation, torso[3 * this.torsoBody],
      0.6 * torso[3 * this.torsoBody + 2]);
    this.update(sim.data);
  }

  aim(distance, azimuth, elevation, x = 0, z = 0.3) {
    // MuJoCo's free camera: azimuth about z from +x, elevation negative looks down
    const az = (azimuth * Math.PI) / 180;
    const el = (elevation * Math.PI) / 180;
    this.controls.target.set(x, 0, z);
    this.camera.position.set(
      x - distance * Math.cos(el) * Math.cos(az),
      -distance * Math.cos(el) * Math.sin(az),
      z - distance * Math.sin(el),
    );
    this.controls.update();
    this.lastX = x;
  }

  /** Place the meshes from geom_xpos and geom_xmat (read afresh: the views detach when the WASM
   * heap grows), or from a recorded frame {xpos, xmat, x}. */
  update(source) {
    const xpos = source.geom_xpos ?? source.xpos;
    const xmat = source.geom_xmat ?? source.xmat;
    const live = source.geom_xpos !== undefined;
    const x = live ? source.xpos[3 * this.torsoBody] : source.x;
    for (const mesh of this.meshes) {
      const g = mesh.userData.geom;
      const p = 3 * g;
      const r = 9 * g;
      const px = mesh.userData.plane ? 2 * Math.round(x / 2) : xpos[p];
      mesh.matrix.set(
        xmat[r], xmat[r + 1], xmat[r + 2], px,
        xmat[r + 3], xmat[r + 4], xmat[r + 5], xpos[p + 1],
        xmat[r + 6], xmat[r + 7], xmat[r + 8], xpos[p + 2],
        0, 0, 0, 1,
      );
      mesh.matrixWorldNeedsUpdate = true;
    }
    if (this.follow) {
      if (this.lastX !== null) {
        const shift = x - this.lastX;
        this.controls.target.x += shift;
        this.camera.position.x += shift;
        this.controls.update();
      }
      this.lastX = x;
    }
    this.draw();
  }

  draw() {
    this.dirty = true;
  }

  /** Draw now if anything changed (the page's animation loop calls it each frame). */
  render(force = false) {
    if (!this.dirty && !force) return false;
    this.renderer.render(this.scene, this.camera);
    this.dirty = false;
    this.frames += 1;
    return true;
  }

  /** A frame to replay later: the geoms' poses and the torso's x. */
  static snapshot(data, torsoBody) {
    return {
      xpos: Float64Array.from(data.geom_xpos),
      xmat: Float64Array.from(data.geom_xmat),
      x: data.xpos[3 * torsoBody],
    };
  }
}

// The learning curve on a <canvas>: reward per step, a running mean over a window of actions, as
// Q-learning goes (the crawler's window plotted the same).

export class Curve {
  constructor(canvas, { window = 50 } = {}) {
    this.canvas = canvas;
    this.window = window;
    this.reset();
  }

  reset() {
    this.rewards = [];
    this.means = [];
    this.sum = 0;
    this.draw();
  }

  push(reward) {
    const r = this.rewards;
    r.push(reward);
    this.sum += reward;
    if (r.length > this.window) this.sum -= r[r.length - 1 - this.window];
    this.means.push(this.sum / Math.min(r.length, this.window));
  }

  draw() {
    const c = this.canvas;
    const g = c.getContext('2d');
    const w = c.width;
    const h = c.height;
    g.fillStyle = '#fff';
    g.fillRect(0, 0, w, h);
    g.strokeStyle = '#ccc';
    g.strokeRect(0.5, 0.5, w - 1, h - 1);
    const m = this.means;
    g.fillStyle = '#333';
    g.font = '11px sans-serif';
    if (!m.length) {
      g.fillText('reward per step (mean of the last 50 actions) appears here as Q-learning runs',
        8, h / 2);
      return;
    }
    let low = Math.min(0, ...sample(m, 2000));
    let high = Math.max(0, ...sample(m, 2000));
    if (high - low < 1e-9) { high += 0.5; low -= 0.5; }
    const pad = 18;
    const y = (v) => h - pad - ((v - low) / (high - low)) * (h - 2 * pad);
    g.strokeStyle = '#999';
    g.beginPath();
    g.moveTo(pad, y(0));
    g.lineTo(w - 4, y(0));
    g.stroke();
    g.strokeStyle = '#c0392b';
    g.lineWidth = 1.5;
    g.beginPath();
    const n = m.length;
    const columns = Math.max(1, w - pad - 4);
    for (let px = 0; px <= columns; px++) {
      const i = Math.min(n - 1, Math.floor((px / columns) * (n - 1)));
      const yy = y(m[i]);
      if (px === 0) g.moveTo(pad + px, yy); else g.lineTo(pad + px, yy);
    }
    g.stroke();
    g.lineWidth = 1;
    g.fillStyle = '#333';
    g.fillText(`${high.toFixed(3)}`, 2, 11);
    g.fillText(`${low.toFixed(3)}`, 2, h - 4);
    g.fillText(`${n} actions; mean reward per step now ${m[n - 1].toFixed(4)}`, pad + 40, 11);
  }
}

function sample(values, count) {
  if (values.length <= count) return values;
  const step = values.length / count;
  return Array.from({ length: count }, (_, k) => values[Math.floor(k * step)]);
}

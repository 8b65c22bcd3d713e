"""The MuJoCo layer: the body's measurements, the action, the sim, the batch, trials,
identification, fidelity's measurements, statics and stage 2."""

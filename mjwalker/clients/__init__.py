"""What users drive the sim through: the Gymnasium and dm_env environments, rendering, the viewer,
live learning and plots."""

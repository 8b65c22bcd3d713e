"""The lab's abstract robot, without MuJoCo: the table, the leg poses, settings, the solvers, named
gaits and the cartoon."""

"""The bodies, as data: each one's legs, poses, torso, feet, camera and fall rule, its model
composed once."""

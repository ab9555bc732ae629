"""Visual ego-motion: forward speed, yaw rate and camera pitch from one camera."""

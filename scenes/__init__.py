"""scenes: world specs (TOML) and the robot description that sim/ turns into MJCF."""

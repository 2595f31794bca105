"""sim: action labels -> motion of a Jackal-like base in MuJoCo worlds, with camera frames."""

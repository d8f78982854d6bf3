"""The landslide: ground path, slide bodies, equation of motion, prescribed motion (no particles here)."""

"""Recording of every topic to MCAP, replay, video rendering and regression checks."""

"""Whole-stack start-up: matches (processes or the lockstep runner), tournaments, self-play."""

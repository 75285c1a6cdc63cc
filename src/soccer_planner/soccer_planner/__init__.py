"""Cellular-automaton path planner of chapter 4."""

"""Global vision of chapter 3: colour classification, run-length encoding, blob analysis,
robot identification."""

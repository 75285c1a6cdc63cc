"""Behaviours, roles and the director of chapter 5."""

"""The hand-written CDR codec of the stack's hot-path messages."""

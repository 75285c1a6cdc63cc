"""soccer-console: a live view of the stack in the browser, with STOP."""

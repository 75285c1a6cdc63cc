"""pymunk simulator replacing the camera and the radio; the one-command match."""

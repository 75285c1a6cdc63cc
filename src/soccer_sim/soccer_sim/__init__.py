"""pymunk simulator that stands in for the overhead camera and the radio: world, opponent
policies, camera renderer, RF receiver and the soccer-sim node."""

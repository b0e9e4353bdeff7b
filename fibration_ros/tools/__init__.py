"""Tools for a user: the command line planner, the demo and the figures. May import any layer."""

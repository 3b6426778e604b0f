"""The Gradescope autograder: the bundle and its runner."""

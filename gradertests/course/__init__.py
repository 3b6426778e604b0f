"""Course tools: the layout, release, publish, lectures, demo and Lab."""

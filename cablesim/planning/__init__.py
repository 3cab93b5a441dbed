"""Motion planning on a robot: the fastest timing of a given path (:mod:`.retime`)."""

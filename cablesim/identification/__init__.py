"""Identification of a robot from recorded runs: the platform's dynamic parameters
(:mod:`cablesim.identification.dynamics`) and the excitation that makes them identifiable
(:mod:`cablesim.identification.excitation`)."""

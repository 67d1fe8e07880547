"""Studies built on many solves: parameter sweeps, Campbell diagrams, mode tracking, veering."""

"""parmca: parallel hybrid continuum / movable-cellular-automata dynamics of complex media."""
__version__ = "0.1.0"

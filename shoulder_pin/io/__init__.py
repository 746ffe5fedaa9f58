"""Files: atomic writes, CSV tables, OpenSim storage (.sto/.mot), recorded motions."""

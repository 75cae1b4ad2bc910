"""Flutter LFTs (dynamic pressure, speed, Mach polynomial fits; mass, damping and stiffness
parameters), nominal and robust match-point margins and their certificates."""

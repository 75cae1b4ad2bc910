"""mu upper and lower bounds: D-G scalings, LMI and barrier solvers, descent, power iteration and
local searches, and the numpy re-verification of every certificate."""

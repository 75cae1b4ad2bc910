"""Real-parameter analysis: exact stability crossings, ray search, frequency-interval covers,
D-G feasibility, skewed mu and branch and bound over a real parameter box."""

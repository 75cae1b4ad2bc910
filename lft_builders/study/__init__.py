"""Studies: TOML study files, the study context and runner, its parts, and reports."""

"""Gust response: models with a gust input, time and frequency responses, discrete and continuous
gusts, matched-filter worst cases and certified worst-case gains (see the submodules)."""

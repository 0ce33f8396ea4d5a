"""Operator studies: course, collisions, trials, protocols, bot, statistics, figures."""

"""Figures (matplotlib, Agg backend): one consistent style for every plot drivedyn writes."""

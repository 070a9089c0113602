"""SOLAR-GP: sparse online locally adaptive regression using Gaussian processes."""

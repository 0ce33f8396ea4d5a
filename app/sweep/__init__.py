"""`dualhoist sweep`: grids and random samples of moves, on a Dask cluster."""

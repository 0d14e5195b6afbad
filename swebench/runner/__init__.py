"""The runner layer: one run (resolve, simulate), study files, the result store and the
executors (processes, serial, Dask). It imports the engine and the core."""

"""The analyses: the talk's table, convergence, stability, work precision, benchmarks and
the talk's figures. Each module that is a command registers its own arguments
(``configure_parser``) and its entry point (``cmd_*``). They import the runner, the engine
and the core."""

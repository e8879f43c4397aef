"""The `vlgrasp` console command: `main` dispatches to one module per subcommand."""

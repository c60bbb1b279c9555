"""HPT4M application: the CLI verbs and the viser workbench (imports hpt4m, never the reverse).

Importing it does nothing: thread limits are set by the CLI's entry point (cli.py), not here."""

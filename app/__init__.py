"""HPT4M application: the CLI verbs and the viser workbench (imports hpt4m, never the reverse)."""

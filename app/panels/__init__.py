"""GUI folders of the workbench, one module per folder; each build(wb) creates its handles and callbacks."""

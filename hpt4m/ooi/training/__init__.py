"""Training of the OOI classifier (`hpt4m train-ooi`): crop datasets (dataset.py) and the fine-tuning loop (train.py).

Apart from the runtime stage on purpose: nothing the engine runs imports this package, and train.py needs the
optional `[train]` extra (torch).
"""

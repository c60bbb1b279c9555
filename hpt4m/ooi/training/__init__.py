"""Training of the OOI classifier (`hpt4m train-ooi`): crop sets and the fine-tuning loop (train.py).

One job a module: crops.py (the labelled crop container, merge, split), augment.py (backgrounds, camera
effects), synthetic.py (simulator object crops), photos.py (user photo and backdrop folders), contact_sheet.py,
clutter.py (random table-top scenes), scene_crops.py (crops cut from those scenes), backbone.py (torch and the
pretrained EfficientNet-Lite0, loaded late), train.py.

Apart from the runtime stage on purpose: nothing the engine runs imports this package, and train.py needs the
optional `[train]` extra (torch).
"""

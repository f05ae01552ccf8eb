"""Training the model on a data set folder, in stages that two CPU cores can afford.

- ``data.py``: the data set in memory, point and sketch draws;
- ``schedule.py``: the paper's step learning-rate schedule;
- ``trainer.py``: the stages (auto-decoder, encoder regression, fine-tuning), checkpoints,
  exact resume, validation, logging, ``torchrun``, and the ``sketch2cloth train`` command.
"""

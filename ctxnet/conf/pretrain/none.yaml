# No cross-subject pretraining: every subject's network starts from random weights.
name: none

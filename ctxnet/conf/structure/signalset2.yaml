# Signalset 2 of the paper (female transradial amputee, 5 classes = phantom grips).
# RECONSTRUCTION: the paper's figure of this structure (Fig. "Signalset 2", panel A) is
# missing from our copy; the boxes below are rebuilt from its text.  Check: 48 of the
# 5! = 120 permutations are feasible.
# Layout: see conf/structure/signalset3.yaml.
name: signalset2
description: >-
  Signalset 2 (5 classes, 10 movements); reconstructed from the paper's text, figure missing.
problem: 2
classes: [precision grip, lateral grip, hook grip, spherical grip, cylindrical grip]
primary: [precision grip, lateral grip, hook grip, spherical grip, cylindrical grip]
secondary: [supination, pronation, wrist flexion, wrist extension, radial deviation]
boxes:
  cylindrical:
    opened_by: cylindrical grip
    interior: [supination, pronation]
  cyl_pronation:
    opened_by: pronation
    parent: cylindrical
    interior: [radial deviation]
  spherical:
    opened_by: spherical grip
    interior: [wrist flexion, wrist extension]

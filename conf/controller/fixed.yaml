# Baseline: wing fixed at camber 0.02, alpha 15 deg (the source study's fixed wing).
kind: fixed
alpha_deg: 15.0
camber: 0.02

# @package _global_
# The rear wing is the NACA m412 family (the default): actuators alpha and camber, the plant the wing dataset's XFOIL
# table, the decider the aero group's model; every group as it is. wing=s1223 puts the flapped S1223 on instead.

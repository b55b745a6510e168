"""wectune.sim"""

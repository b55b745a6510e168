"""wectune.waves"""

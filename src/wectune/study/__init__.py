"""wectune.study"""

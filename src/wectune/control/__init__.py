"""wectune.control"""

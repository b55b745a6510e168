"""wectune.estimators"""

"""wectune.hydro"""

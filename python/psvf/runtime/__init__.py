"""psvf.runtime"""

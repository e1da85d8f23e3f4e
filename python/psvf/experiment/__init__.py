"""psvf.experiment"""

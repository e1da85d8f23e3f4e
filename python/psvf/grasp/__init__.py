"""psvf.grasp"""

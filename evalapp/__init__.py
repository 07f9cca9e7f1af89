"""SkillForge Arena: blinded paired human evaluation of Minecraft agents.

``create_app`` is the Flask application factory (flaskr style).
"""

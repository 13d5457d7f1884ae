"""The scripted expert: its plan, its settings, its checks and its recorded demos."""

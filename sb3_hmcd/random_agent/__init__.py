from sb3_hmcd.random_agent.random_agent import RandomAgent, RandomPolicy

__all__ = ["RandomAgent", "RandomPolicy"]

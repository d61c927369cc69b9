from sb3_hmcd.hmcd.hmcd import HMCD

__all__ = ["HMCD"]

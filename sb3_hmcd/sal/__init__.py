from sb3_hmcd.sal.sal import SAL

__all__ = ["SAL"]

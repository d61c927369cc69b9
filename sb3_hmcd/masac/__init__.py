from sb3_hmcd.masac.masac import MASAC

__all__ = ["MASAC"]

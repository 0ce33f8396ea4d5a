"""The live-crane service: one owner of simulator, drives, channels, shapers and pendant."""

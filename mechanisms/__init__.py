"""Mechanism files shipped with flexnet (``flexnet info sr4dof``); the
package ``flexnet.mechanisms`` is this folder (see :mod:`flexnet.format.library`)."""

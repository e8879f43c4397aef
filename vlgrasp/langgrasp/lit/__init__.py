"""Lightning training of Language-Grasp: the LightningModule over the networks, the criterion
(one method per loss term), the stage table, training targets, the trainer with
`precision: auto`, and callbacks."""

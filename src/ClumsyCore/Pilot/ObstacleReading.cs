namespace ClumsyCore;

/// <summary>The distance to the nearest obstacle along the direction of travel.</summary>
/// <param name="Distance">mm; <see cref="double.PositiveInfinity"/> when nothing is in range.</param>
/// <param name="Timestamp">When it was measured, on the pilot's clock.</param>
/// <param name="Valid">False when the sensor has no reading (failed, blinded, not started).</param>
public readonly record struct ObstacleReading(double Distance, long Timestamp, bool Valid);

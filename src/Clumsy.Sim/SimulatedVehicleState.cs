namespace Clumsy.Sim;

/// <summary>The true state of a <see cref="SimulatedVehicle"/> at one instant, for tests and plots.</summary>
/// <param name="Timestamp">When, on the vehicle's clock, ns.</param>
/// <param name="X">Rear-axle centre, X, mm.</param>
/// <param name="Y">Rear-axle centre, Y, mm.</param>
/// <param name="Heading">rad, within ±π.</param>
/// <param name="Speed">Actual drive-wheel speed, mm/s.</param>
/// <param name="SteeringAngle">Actual steering angle, rad.</param>
/// <param name="Odometer">Distance travelled by the reference point, mm.</param>
/// <param name="CommandedSpeed">The wheel speed commanded, mm/s.</param>
/// <param name="CommandedAngle">The steering angle commanded, rad.</param>
public readonly record struct SimulatedVehicleState(
    long Timestamp,
    double X,
    double Y,
    double Heading,
    double Speed,
    double SteeringAngle,
    double Odometer,
    double CommandedSpeed,
    double CommandedAngle);

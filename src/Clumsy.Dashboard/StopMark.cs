namespace Clumsy.Dashboard;

/// <summary>Where and why the vehicle stopped.</summary>
/// <param name="Time">Seconds since the run's start.</param>
/// <param name="X">mm.</param>
/// <param name="Y">mm.</param>
/// <param name="Why">What stopped it.</param>
/// <param name="Task">The DriveTask that was stopped.</param>
internal readonly record struct StopMark(double Time, double X, double Y, string Why, string Task);

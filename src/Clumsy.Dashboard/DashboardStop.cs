namespace Clumsy.Dashboard;

/// <summary>Where and why a vehicle stopped.</summary>
/// <param name="Time">Seconds since the run's start.</param>
/// <param name="X">mm.</param>
/// <param name="Y">mm.</param>
/// <param name="Why">What stopped it (obstacle, watchdog, DriveStop, cancel, …).</param>
/// <param name="Task">What was running (a DriveTask's name, a mission's row and action).</param>
public sealed record DashboardStop(double Time, double X, double Y, string Why, string Task);

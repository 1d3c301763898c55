namespace Clumsy.Dashboard;

/// <summary>The buttons of the page.</summary>
public enum DashboardCommand
{
    /// <summary>Pause: the vehicle stops now and is held (a mission's <see cref="Clumsy.Sim.Missions.MissionRunView.PauseMotion"/>; a VDA 5050 vehicle's <c>startPause</c>).</summary>
    Pause,

    /// <summary>Resume: the queue goes on (also after a safety stop); <c>stopPause</c>.</summary>
    Resume,

    /// <summary>Cancel: the queue's <c>Stop</c> (the running row fails, the rest are skipped); <c>cancelOrder</c>.</summary>
    Cancel,

    /// <summary>Emergency stop: the pilot's <c>DriveStop()</c>, every drive zeroed at once.</summary>
    EmergencyStop,
}
